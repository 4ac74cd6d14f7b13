#include "solver/apply/apply.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "io/depth_rays.h"
#include "io/error.h"
#include "residuals/depth_model.h"
#include "residuals/rigid.h"

namespace rigcal {

namespace {

void CheckDepthSize(const DepthCalibration& model, cv::Size expected, const cv::Mat1w& raw) {
  if (raw.empty()) throw Error("depth map is empty");
  if (!model.distortion_map.empty()) expected = model.distortion_map.size();
  if (raw.size() != expected)
    throw Error("depth map is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) + " but the calibration's " +
                (model.distortion_map.empty() ? std::string("ir camera") : std::string("D")) + " is " +
                std::to_string(expected.width) + "x" + std::to_string(expected.height));
}

}  // namespace

DepthCorrectionTable::DepthCorrectionTable(const DepthCalibration& model) : measurement_(model.measurement), corrector_(model.Corrector()) {
  // Affine in D when the correction at D = 2 is twice the one at D = 1 (polynomial, linear): then two
  // numbers per raw value serve every pixel. Checked over the raw range, not assumed per model.
  a_.assign(65536, 0.0f);
  b_.assign(65536, 0.0f);
  affine_ = true;
  for (int raw = 0; raw < 65536; ++raw) {
    if (!measurement_.IsMeasurement(raw)) continue;
    const double m = measurement_.Value(raw);
    double z0, z1, z2;
    if (!corrector_.Corrected(0.0, m, &z0) || !corrector_.Corrected(1.0, m, &z1) || !corrector_.Corrected(2.0, m, &z2)) {
      a_[raw] = std::nanf("");  // no correction for this value
      continue;
    }
    a_[raw] = static_cast<float>(z0);
    b_[raw] = static_cast<float>(z1 - z0);
    if (std::abs((z2 - z0) - 2 * (z1 - z0)) > 1e-6 * std::max(1.0, z0)) affine_ = false;
  }
}

float DepthCorrectionTable::CorrectedByModel(float raw, float d) const {
  double z;
  if (!corrector_.Corrected(d, measurement_.Value(raw), &z)) return 0.0f;
  return z > 0 ? static_cast<float>(z) : -1.0f;
}

cv::Mat1f CorrectedDepthMm(const DepthCalibration& model, const cv::Mat1w& raw) {
  CheckDepthSize(model, raw.size(), raw);
  const DepthCorrectionTable table(model);
  cv::Mat1f out(raw.size(), 0.0f);
  for (int v = 0; v < raw.rows; ++v) {
    for (int u = 0; u < raw.cols; ++u) {
      if (!model.measurement.IsMeasurement(raw(v, u))) continue;
      // -1: a measurement the correction made invalid; 0 stays "no measurement"
      const float z = table.Corrected(raw(v, u), static_cast<float>(model.D(u, v)));
      out(v, u) = z == 0.0f ? -1.0f : z;
    }
  }
  return out;
}

void CheckDepthMapSize(const RigCalibration& calib, cv::Size size) {
  auto text = [](cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); };
  if (calib.Has("ir")) {
    const Camera& ir = calib.cameras.at("ir");
    const cv::Size ir_size(ir.width, ir.height);
    if (ir_size != size) throw Error("depth map is " + text(size) + " but the calibration's ir camera is " + text(ir_size));
  }
  if (calib.depth && !calib.depth->distortion_map.empty() && calib.depth->distortion_map.size() != size)
    throw Error("depth map is " + text(size) + " but the calibration's D is " + text(calib.depth->distortion_map.size()));
}

CorrectedDepth CorrectDepthMap(const DepthCalibration& model, const cv::Mat1w& raw) {
  const cv::Mat1f mm = CorrectedDepthMm(model, raw);
  CorrectedDepth out;
  out.depth = cv::Mat1w(raw.size(), uint16_t(0));
  for (int v = 0; v < raw.rows; ++v) {
    for (int u = 0; u < raw.cols; ++u) {
      if (!model.measurement.IsMeasurement(raw(v, u))) continue;
      const double value = std::round(mm(v, u));
      if (!(mm(v, u) > 0) || !(value >= 1 && value <= 65535)) {
        ++out.out_of_range;
        continue;
      }
      out.depth(v, u) = static_cast<uint16_t>(value);
    }
  }
  return out;
}

std::string RegistrationOptions::Validate() const {
  if (!(max_step > 0 && max_step < 1)) return "max_step must be in (0, 1)";
  if (!(occlusion_guard_px >= 0 && occlusion_guard_px <= 50)) return "occlusion_guard_px must be in [0, 50]";
  return "";
}

DepthRegistration::DepthRegistration(const RigCalibration& calib, const Rectification& rect, const RegistrationOptions& options)
    : rect_(rect), options_(options) {
  if (!calib.depth) throw Error("the calibration has no depth model");
  if (!calib.Has("ir")) throw Error("the calibration has no ir camera");
  if (!calib.T_left_ir) throw Error("the calibration has no T_left_ir");
  if (const std::string why = options.Validate(); !why.empty()) throw Error(why);
  model_ = *calib.depth;
  table_ = std::make_shared<DepthCorrectionTable>(model_);
  const Camera& ir = calib.cameras.at("ir");
  depth_size_ = cv::Size(ir.width, ir.height);
  if (!model_.distortion_map.empty() && model_.distortion_map.size() != depth_size_)
    throw Error("the calibration's ir camera is " + std::to_string(ir.width) + "x" + std::to_string(ir.height) + " but its D is " +
                std::to_string(model_.distortion_map.cols) + "x" + std::to_string(model_.distortion_map.rows) +
                ": depth maps cannot be registered with both");
  const Eigen::Matrix4d T_rect_ir = rect.RectFromLeft() * *calib.T_left_ir;
  const Eigen::Matrix3d R = T_rect_ir.topLeftCorner<3, 3>();
  const cv::Mat3d rays = DepthRayMap(ir, depth_size_, model_.shift_u_px, model_.shift_v_px);
  rays_x_.create(depth_size_), rays_y_.create(depth_size_), rays_z_.create(depth_size_);
  for (int v = 0; v < rays.rows; ++v) {
    for (int u = 0; u < rays.cols; ++u) {
      const cv::Vec3d& r = rays(v, u);
      const Eigen::Vector3d a = R * Eigen::Vector3d(r[0], r[1], r[2]);  // NaN stays NaN
      rays_x_(v, u) = static_cast<float>(a.x()), rays_y_(v, u) = static_cast<float>(a.y()), rays_z_(v, u) = static_cast<float>(a.z());
    }
  }
  t_rect_ir_ = cv::Vec3f(static_cast<float>(T_rect_ir(0, 3)), static_cast<float>(T_rect_ir(1, 3)), static_cast<float>(T_rect_ir(2, 3)));
  fx_ = static_cast<float>(rect.P1.at<double>(0, 0));
  fy_ = static_cast<float>(rect.P1.at<double>(1, 1));
  cx_ = static_cast<float>(rect.P1.at<double>(0, 2));
  cy_ = static_cast<float>(rect.P1.at<double>(1, 2));
  if (options.occlusion_guard_px > 0)
    guard_px_ = std::max(1, static_cast<int>(std::ceil(options.occlusion_guard_px * rect.FocalPx() / ir.fx())));
}

namespace {

struct Vertex {
  float x, y, w;  // rectified pixel, 1 / Z there
  float z;        // corrected Z in the depth map (the continuity test); 0 = no vertex
};

inline int FloorInt(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i));
}
inline int CeilInt(float x) {
  const int i = static_cast<int>(x);
  return i + (x > static_cast<float>(i));
}

// Rasterises one triangle into the inverse-depth buffer: pixel centres inside it (with a tolerance so
// that shared edges leave no cracks) get the larger of their value and the interpolated 1/Z.
inline void Rasterise(const Vertex& a, const Vertex& b, const Vertex& c, cv::Mat1f* inv_z) {
  const int x0 = std::max(0, CeilInt(std::min(a.x, std::min(b.x, c.x))));
  const int x1 = std::min(inv_z->cols - 1, FloorInt(std::max(a.x, std::max(b.x, c.x))));
  if (x0 > x1) return;
  const int y0 = std::max(0, CeilInt(std::min(a.y, std::min(b.y, c.y))));
  const int y1 = std::min(inv_z->rows - 1, FloorInt(std::max(a.y, std::max(b.y, c.y))));
  if (y0 > y1) return;
  // Barycentric coordinates of b and c relative to a (small numbers: no cancellation in float).
  const float e1x = b.x - a.x, e1y = b.y - a.y, e2x = c.x - a.x, e2y = c.y - a.y;
  const float area = e1x * e2y - e1y * e2x;
  if (!(std::abs(area) > 1e-12f)) return;
  const float inv_area = 1.0f / area;
  const float dwb = b.w - a.w, dwc = c.w - a.w;
  const float eps = -1e-4f;
  for (int y = y0; y <= y1; ++y) {
    float* row = (*inv_z)[y];
    const float qy = static_cast<float>(y) - a.y;
    for (int x = x0; x <= x1; ++x) {
      const float qx = static_cast<float>(x) - a.x;
      const float l1 = (qx * e2y - qy * e2x) * inv_area;
      const float l2 = (e1x * qy - e1y * qx) * inv_area;
      if (l1 < eps || l2 < eps || 1.0f - l1 - l2 < eps) continue;
      const float w = a.w + l1 * dwb + l2 * dwc;
      if (w > row[x]) row[x] = w;
    }
  }
}

// floor(b) for |b| < 2^22 in float operations only (rounded to the nearest by the 1.5 * 2^23 trick,
// then down), so that a loop over it vectorises.
inline float FloorSmall(float b) {
  const float r = (b + 12582912.0f) - 12582912.0f;
  return r > b ? r - 1.0f : r;
}

// A 2x2 block on one surface split along 00-11 into triangles A (00, 10, 11) and B (00, 11, 01):
// the edges relative to p00 and the reciprocal areas, and the 1/Z at a pixel centre (qx, qy) relative
// to p00 (0 outside both, with a tolerance so that shared edges leave no cracks). One definition for
// the scalar drawing and the vectorised single-pixel path, so that both give the same bits.
struct Quad {
  float ax, ay, dx, dy, cx, cy, inv_a, inv_b, w00, wa, wd, wc;
  int use_a, use_b;
};
inline Quad MakeQuad(float x00, float y00, float w00, float x10, float y10, float w10, float x01, float y01, float w01,
                     float x11, float y11, float w11) {
  Quad q;
  q.ax = x10 - x00, q.ay = y10 - y00, q.dx = x11 - x00, q.dy = y11 - y00, q.cx = x01 - x00, q.cy = y01 - y00;
  const float area_a = q.ax * q.dy - q.ay * q.dx, area_b = q.dx * q.cy - q.dy * q.cx;
  q.use_a = std::abs(area_a) > 1e-12f, q.use_b = std::abs(area_b) > 1e-12f;
  q.inv_a = q.use_a ? 1.0f / area_a : 0.0f, q.inv_b = q.use_b ? 1.0f / area_b : 0.0f;
  q.w00 = w00, q.wa = w10 - w00, q.wd = w11 - w00, q.wc = w01 - w00;
  return q;
}
inline float QuadInverseDepth(const Quad& q, float qx, float qy) {
  const float eps = -1e-4f;
  // Both triangles' barycentric weights; branch-free selection (the pixel is in A, in B or in neither).
  const float la1 = (qx * q.dy - qy * q.dx) * q.inv_a, la2 = (q.ax * qy - q.ay * qx) * q.inv_a;  // weights of p10, p11
  const float lb1 = (qx * q.cy - qy * q.cx) * q.inv_b, lb2 = (q.dx * qy - q.dy * qx) * q.inv_b;  // weights of p11, p01
  const int in_a = q.use_a & (la1 >= eps) & (la2 >= eps) & (1.0f - la1 - la2 >= eps);
  const int in_b = q.use_b & (lb1 >= eps) & (lb2 >= eps) & (1.0f - lb1 - lb2 >= eps);
  const float wa_px = q.w00 + la1 * q.wa + la2 * q.wd, wb_px = q.w00 + lb1 * q.wd + lb2 * q.wc;
  return in_a ? wa_px : (in_b ? wb_px : 0.0f);
}

// ceil(b) for |b| < 2^22, as FloorSmall.
inline float CeilSmall(float b) { return -FloorSmall(-b); }

// One row pair's blocks, marked for drawing (docs/apply.md, "Speed"). 0: nothing to draw (no corner,
// or one surface between pixel centres: 55% of the default rig's blocks, whose view is coarser than
// the depth map). 2: one surface with exactly one pixel centre in its bounding box (99% of the default
// rig's other blocks, counted over its 38 maps), drawn here in the vectorised pass: `cell` is that pixel's offset in
// the buffer (-1: outside the image) and `w` its 1/Z (0: the centre is in neither triangle), by the
// same arithmetic as RasteriseQuad. 1: the scalar pass draws it (a corner missing, a step, or more
// than one pixel centre). Planes of a row of vertices (x0, y0, w0, z0) and of the next (x1, ...).
struct RowPlanes {
  const float *__restrict x, *__restrict y, *__restrict w, *__restrict z;
};
// AVX2 where the processor has it (chosen at load time; the same arithmetic, so the same result): 1.4x
// the whole registration's speed on the default rig (docs/apply.md, "Speed").
__attribute__((target_clones("avx2", "default"))) void MarkBlocks(int W, RowPlanes r0, RowPlanes r1, float step, cv::Size image,
                                                                 int* __restrict need, int* __restrict cell,
                                                                 float* __restrict wcell) {
  const float xlast = static_cast<float>(image.width - 1), ylast = static_cast<float>(image.height - 1);
  const float width = static_cast<float>(image.width);
  // The pixel's offset is computed in float, exact below 2^24 pixels; larger views draw every block in
  // the scalar pass.
  const int exact = image.area() < (1 << 24);
  for (int u = 0; u + 1 < W; ++u) {
    const float a = r0.z[u], b = r0.z[u + 1], c = r1.z[u], d = r1.z[u + 1];
    const int any = (a > 0) | (b > 0) | (c > 0) | (d > 0), all = (a > 0) & (b > 0) & (c > 0) & (d > 0);
    const float lo = std::min(std::min(a, b), std::min(c, d)), hi = std::max(std::max(a, b), std::max(c, d));
    const float x00 = r0.x[u], x10 = r0.x[u + 1], x01 = r1.x[u], x11 = r1.x[u + 1];
    const float y00 = r0.y[u], y10 = r0.y[u + 1], y01 = r1.y[u], y11 = r1.y[u + 1];
    const float xmn = std::max(std::min(std::min(x00, x10), std::min(x01, x11)), -1e6f);
    const float xmx = std::min(std::max(std::max(x00, x10), std::max(x01, x11)), 1e6f);
    const float ymn = std::max(std::min(std::min(y00, y10), std::min(y01, y11)), -1e6f);
    const float ymx = std::min(std::max(std::max(y00, y10), std::max(y01, y11)), 1e6f);
    const float px = CeilSmall(xmn), py = CeilSmall(ymn);
    const int centre = static_cast<int>(FloorSmall(xmx) >= xmn) & static_cast<int>(FloorSmall(ymx) >= ymn);
    const int one_surface = all & static_cast<int>(hi <= lo * step);
    const int single = exact & one_surface & static_cast<int>(FloorSmall(xmx) == px) & static_cast<int>(FloorSmall(ymx) == py);
    const int marked = any & ((1 - one_surface) | centre);
    need[u] = marked + (marked & single);  // no integer multiply: SSE2 has none for 32-bit lanes
    // The single pixel centre (px, py) against both triangles.
    const Quad q = MakeQuad(x00, y00, r0.w[u], x10, y10, r0.w[u + 1], x01, y01, r1.w[u], x11, y11, r1.w[u + 1]);
    wcell[u] = QuadInverseDepth(q, px - x00, py - y00);
    const int inside = (px >= 0.0f) & (px <= xlast) & (py >= 0.0f) & (py <= ylast) & single;
    // In float (exact, see above): SSE2 has no 32-bit integer multiply.
    cell[u] = inside ? static_cast<int>(py * width + px) : -1;
  }
}

// A 2x2 block on one surface: both triangles (split along 00-11) in one pass over the block's pixels.
inline void RasteriseQuad(const Vertex& p00, const Vertex& p10, const Vertex& p01, const Vertex& p11, cv::Mat1f* inv_z) {
  const float xmin = std::min(std::min(p00.x, p10.x), std::min(p01.x, p11.x));
  const float xmax = std::max(std::max(p00.x, p10.x), std::max(p01.x, p11.x));
  const int x0 = std::max(0, CeilInt(xmin)), x1 = std::min(inv_z->cols - 1, FloorInt(xmax));
  if (x0 > x1) return;
  const float ymin = std::min(std::min(p00.y, p10.y), std::min(p01.y, p11.y));
  const float ymax = std::max(std::max(p00.y, p10.y), std::max(p01.y, p11.y));
  const int y0 = std::max(0, CeilInt(ymin)), y1 = std::min(inv_z->rows - 1, FloorInt(ymax));
  if (y0 > y1) return;
  const Quad q = MakeQuad(p00.x, p00.y, p00.w, p10.x, p10.y, p10.w, p01.x, p01.y, p01.w, p11.x, p11.y, p11.w);
  for (int y = y0; y <= y1; ++y) {
    float* row = (*inv_z)[y];
    const float qy = static_cast<float>(y) - p00.y;
    for (int x = x0; x <= x1; ++x) row[x] = std::max(row[x], QuadInverseDepth(q, static_cast<float>(x) - p00.x, qy));
  }
}

// What takes a depth pixel's corrected Z to the rectified view: its ray in the rectified frame (row
// pointers), T_rect_ir's translation and P1's intrinsics.
struct RowProjection {
  const float *__restrict ax, *__restrict ay, *__restrict az;
  float tx, ty, tz, fx, fy, cx, cy;
};

// A row's depths to vertices: rectified pixel (x, y), 1/Z (w) and the depth kept for the continuity
// test (zv: 0 = no vertex, which needs a positive depth in front of the rectified camera; NaN rays
// fail too); the bounds of the row's vertices widen `box` (xmin, xmax, ymin, ymax). Vectorised:
// unaliased pointers and local constants (read through `this` it was not: -fopt-info-vec).
__attribute__((target_clones("avx2", "default"))) void ProjectRow(int W, const RowProjection& p, const float* __restrict z,
                                                                 float* __restrict x, float* __restrict y, float* __restrict w,
                                                                 float* __restrict zv, float* __restrict box) {
  const float* __restrict ax = p.ax;
  const float* __restrict ay = p.ay;
  const float* __restrict az = p.az;
  const float tx = p.tx, ty = p.ty, tz = p.tz, fx = p.fx, fy = p.fy, cx = p.cx, cy = p.cy;
  for (int u = 0; u < W; ++u) {
    const float d = z[u];
    const float X = d * ax[u] + tx, Y = d * ay[u] + ty, Zr = d * az[u] + tz;
    const float iz = 1.0f / Zr;
    const bool ok = (d > 0) & (iz > 0) & (iz < 1e30f);
    x[u] = fx * X * iz + cx, y[u] = fy * Y * iz + cy, w[u] = iz, zv[u] = ok ? d : 0.0f;
  }
  // The bounds in 8 lanes (as a min/max reduction of selected values the loop does not vectorise).
  float lo_x[8], hi_x[8], lo_y[8], hi_y[8];
  for (int k = 0; k < 8; ++k) lo_x[k] = box[0], hi_x[k] = box[1], lo_y[k] = box[2], hi_y[k] = box[3];
  int u = 0;
  for (; u + 8 <= W; u += 8) {
    for (int k = 0; k < 8; ++k) {
      const bool ok = zv[u + k] > 0;
      const float xl = ok ? x[u + k] : 1e30f, xh = ok ? x[u + k] : -1e30f;
      const float yl = ok ? y[u + k] : 1e30f, yh = ok ? y[u + k] : -1e30f;
      lo_x[k] = xl < lo_x[k] ? xl : lo_x[k], hi_x[k] = xh > hi_x[k] ? xh : hi_x[k];
      lo_y[k] = yl < lo_y[k] ? yl : lo_y[k], hi_y[k] = yh > hi_y[k] ? yh : hi_y[k];
    }
  }
  for (; u < W; ++u) {
    if (!(zv[u] > 0)) continue;
    lo_x[0] = std::min(lo_x[0], x[u]), hi_x[0] = std::max(hi_x[0], x[u]);
    lo_y[0] = std::min(lo_y[0], y[u]), hi_y[0] = std::max(hi_y[0], y[u]);
  }
  for (int k = 0; k < 8; ++k)
    box[0] = std::min(box[0], lo_x[k]), box[1] = std::max(box[1], hi_x[k]), box[2] = std::min(box[2], lo_y[k]),
    box[3] = std::max(box[3], hi_y[k]);
}

}  // namespace

cv::Mat1f DepthRegistration::Register(const cv::Mat1w& raw) const {
  cv::Mat1f out;
  Register(raw, &out);
  return out;
}

namespace {

// Z' = a[raw] + b[raw] d for a row of measurements (0 elsewhere, and where Z' is not positive or the
// model has none): the correction's common case, vectorised (a gather per table with AVX2).
__attribute__((target_clones("avx2", "default"))) void CorrectRowAffine(int W, const uint16_t* __restrict r,
                                                                       const float* __restrict dr, DepthMeasurement meas,
                                                                       const float* __restrict a, const float* __restrict b,
                                                                       float* __restrict z) {
  for (int u = 0; u < W; ++u) {
    const int raw = r[u];
    const float c = a[raw] + b[raw] * (dr ? dr[u] : 0.0f);
    // Raw 0 (a valid disparity) has no depth; NaN (no correction) fails the comparison.
    z[u] = (meas.IsMeasurement(raw) & (raw != 0) & (c > 0.0f)) ? c : 0.0f;
  }
}

}  // namespace

// Row v's corrected depths: hole filling from the raw values, then Z' = Z + f(Z) D; 0 = none.
void DepthRegistration::CorrectRow(const cv::Mat1w& raw, int v, float step, bool fill_holes, float* __restrict z) const {
  const int W = raw.cols, H = raw.rows;
  const DepthMeasurement& meas = model_.measurement;
  const uint16_t* r = raw[v];
  const float* dr = model_.distortion_map.empty() ? nullptr : model_.distortion_map[v];
  const DepthCorrectionTable& table = *table_;
  auto corrected = [&](float m, int u) { return m == 0.0f ? 0.0f : std::max(0.0f, table.Corrected(m, dr ? dr[u] : 0.0f)); };
  if (table.A()) {
    CorrectRowAffine(W, r, dr, meas, table.A(), table.B(), z);
  } else {
    for (int u = 0; u < W; ++u) z[u] = meas.IsMeasurement(r[u]) ? corrected(r[u], u) : 0.0f;
  }
  if (!fill_holes || v == 0 || v + 1 >= H) return;
  const uint16_t* up = raw[v - 1];
  const uint16_t* down = raw[v + 1];
  for (int u = 1; u + 1 < W; ++u) {
    if (meas.IsMeasurement(r[u])) continue;
    const uint16_t n[8] = {up[u - 1], up[u], up[u + 1], r[u - 1], r[u + 1], down[u - 1], down[u], down[u + 1]};
    int count = 0;
    uint16_t lo = 65535, hi = 0;
    float sum = 0.0f;
    for (uint16_t x : n) {
      if (!meas.IsMeasurement(x)) continue;
      ++count;
      lo = std::min(lo, x), hi = std::max(hi, x), sum += x;
    }
    // No measurement stays none (a model's correction of 0 is not 0 in general).
    if (count >= 6 && hi <= lo * step) z[u] = corrected(sum / count, u);
  }
}

namespace {

// One row of vertices, by plane: rectified x, y, 1/Z and the corrected Z (0 = no vertex).
struct VertexRow {
  std::vector<float> x, y, w, z;  // by plane, for the vectorised MarkBlocks
  std::vector<Vertex> v;          // the same as vertices, for the scalar drawing (one load each)
  void Resize(int n) { x.resize(n), y.resize(n), w.resize(n), z.resize(n), v.resize(n); }
};

// The guarding corner of a block with a missing corner or a step: where it lands and its 1/Z.
struct Guard {
  float x, y, w;
};

// The blocks between two vertex rows that MarkBlocks marks: its single pixels, the others' triangles
// into inv_z, and the guarding corner of each block with a missing corner or a step.
void DrawBlockRow(const VertexRow& r0, const VertexRow& r1, const int* need, const int* cell, const float* wcell, float step,
                  bool guard, cv::Mat1f* inv_z, std::vector<Guard>* guards) {
  auto joined = [step](const Vertex& a, const Vertex& b, const Vertex& c) {
    const float lo = std::min(a.z, std::min(b.z, c.z)), hi = std::max(a.z, std::max(b.z, c.z));
    return lo > 0 && hi <= lo * step;
  };
  const int W = static_cast<int>(r0.x.size());
  const Vertex* __restrict v0 = r0.v.data();
  const Vertex* __restrict v1 = r1.v.data();
  float* const buffer = inv_z->ptr<float>(0);  // continuous (created by Register)
  float scratch[16] = {};  // where the blocks without a pixel write (branch-free; a rotating slot avoids a store chain)
  for (int u = 0; u + 1 < W; ++u) {
    if (need[u] != 1) {
      float* p = cell[u] >= 0 && need[u] == 2 ? buffer + cell[u] : scratch + (u & 15);
      *p = std::max(*p, need[u] == 2 ? wcell[u] : 0.0f);
      continue;
    }
    const Vertex &p00 = v0[u], &p10 = v0[u + 1], &p01 = v1[u], &p11 = v1[u + 1];
    const int valid = (p00.z > 0) + (p10.z > 0) + (p01.z > 0) + (p11.z > 0);
    if (valid == 0) continue;
    if (valid == 4) {
      const float lo = std::min(std::min(p00.z, p10.z), std::min(p01.z, p11.z));
      const float hi = std::max(std::max(p00.z, p10.z), std::max(p01.z, p11.z));
      if (hi <= lo * step) {  // the common case: one surface
        RasteriseQuad(p00, p10, p01, p11, inv_z);
        continue;
      }
      const bool a = joined(p00, p10, p11), b = joined(p00, p11, p01);
      if (a) Rasterise(p00, p10, p11, inv_z);
      if (b) Rasterise(p00, p11, p01, inv_z);
      if (a && b) continue;
    } else if (valid == 3) {
      // The one triangle of the three valid corners.
      if (!(p00.z > 0)) {
        if (joined(p10, p11, p01)) Rasterise(p10, p11, p01, inv_z);
      } else if (!(p10.z > 0)) {
        if (joined(p00, p11, p01)) Rasterise(p00, p11, p01, inv_z);
      } else if (!(p01.z > 0)) {
        if (joined(p00, p10, p11)) Rasterise(p00, p10, p11, inv_z);
      } else if (joined(p00, p10, p01)) {
        Rasterise(p00, p10, p01, inv_z);
      }
    }
    if (guard) {
      const Vertex* c[4] = {&p00, &p10, &p01, &p11};
      int best = -1;
      for (int k = 0; k < 4; ++k)
        if (c[k]->z > 0 && (best < 0 || c[k]->w > c[best]->w)) best = k;
      guards->push_back({c[best]->x, c[best]->y, c[best]->w});
    }
  }
}

}  // namespace

// One pass over the rows: each row's vertices are made (correction, 3D, projection) and the blocks
// between it and the row before are drawn at once, so that only two rows of vertices exist (they
// stay in cache; with the whole frame's vertices in memory, 4.9 MB per frame were written and read
// again: docs/apply.md, "Speed").
void DepthRegistration::Corrected(const cv::Mat1w& raw, cv::Mat1f* corrected) const {
  CheckDepthSize(model_, depth_size_, raw);
  corrected->create(raw.size());
  const float step = 1.0f + static_cast<float>(options_.max_step);
  for (int v = 0; v < raw.rows; ++v) CorrectRow(raw, v, step, false, (*corrected)[v]);
}

void DepthRegistration::Register(const cv::Mat1w& raw, cv::Mat1f* registered) const {
  CheckDepthSize(model_, depth_size_, raw);
  const int W = raw.cols, H = raw.rows;
  const float step = 1.0f + static_cast<float>(options_.max_step);
  // The output holds 1/Z while rasterising (the larger, nearer, wins); reused when it has the size.
  registered->create(rect_.size);
  cv::Mat1f& inv_z = *registered;
  inv_z.setTo(0.0f);
  thread_local VertexRow rows[2];  // per thread, reused across frames
  thread_local std::vector<float> zrow;
  thread_local std::vector<int> need, cell;
  thread_local std::vector<float> wcell;
  thread_local std::vector<Guard> guards;
  rows[0].Resize(W), rows[1].Resize(W), zrow.resize(W), need.resize(W), cell.resize(W), wcell.resize(W);
  guards.clear();
  float box[4] = {1e30f, -1e30f, 1e30f, -1e30f};  // the vertices' bounds: xmin, xmax, ymin, ymax
  for (int v = 0; v < H; ++v) {
    VertexRow& cur = rows[v & 1];
    const VertexRow& prev = rows[(v + 1) & 1];
    float* __restrict z = zrow.data();
    CorrectRow(raw, v, step, options_.fill_holes, z);
    float* __restrict rx = cur.x.data();
    float* __restrict ry = cur.y.data();
    float* __restrict rw = cur.w.data();
    float* __restrict rz = cur.z.data();
    ProjectRow(W, {rays_x_[v], rays_y_[v], rays_z_[v], t_rect_ir_[0], t_rect_ir_[1], t_rect_ir_[2], fx_, fy_, cx_, cy_}, z, rx, ry,
               rw, rz, box);
    Vertex* __restrict out = cur.v.data();
    for (int u = 0; u < W; ++u) out[u] = {rx[u], ry[u], rw[u], rz[u]};
    if (v == 0) continue;
    MarkBlocks(W, {prev.x.data(), prev.y.data(), prev.w.data(), prev.z.data()}, {rx, ry, rw, rz}, step, inv_z.size(), need.data(),
               cell.data(), wcell.data());
    DrawBlockRow(prev, cur, need.data(), cell.data(), wcell.data(), step, guard_px_ > 0, &inv_z, &guards);
  }
  // Occlusion guard: around each guarding corner, depths farther than it by more than max_step are
  // dropped (the near surface may have lost pixels there, and what shows through is hidden from the
  // left camera).
  const int G = guard_px_;
  for (const Guard& p : guards) {
    const float limit = p.w / step;
    const int gx = static_cast<int>(std::lround(p.x)), gy = static_cast<int>(std::lround(p.y));
    const int xa = std::max(0, gx - G), xb = std::min(inv_z.cols - 1, gx + G);
    const int ya = std::max(0, gy - G), yb = std::min(inv_z.rows - 1, gy + G);
    for (int y = ya; y <= yb; ++y) {
      float* row = inv_z[y];
      for (int x = xa; x <= xb; ++x)
        if (row[x] > 0 && row[x] < limit) row[x] = -row[x];  // dropped; still compares as farther
    }
  }
  // 1/Z -> Z in place, within the footprint of the vertices (the rest is 0).
  const int fx0 = std::max(0, FloorInt(box[0])), fx1 = std::min(inv_z.cols - 1, CeilInt(box[1]));
  for (int y = std::max(0, FloorInt(box[2])); y <= std::min(inv_z.rows - 1, CeilInt(box[3])); ++y) {
    float* w = inv_z[y];
    for (int x = fx0; x <= fx1; ++x) {
      // Branch-free (a lane without depth divides by 1e-30 and is multiplied by 0), so that it vectorises.
      const float iw = w[x];
      w[x] = static_cast<float>(iw > 0) * (1.0f / std::max(iw, 1e-30f));
    }
  }
}

cv::Mat1f DepthRegistration::Disparity(const cv::Mat1f& registered_mm) const {
  const double fb = rect_.FocalPx() * rect_.BaselineMm();
  if (!(fb > 0)) throw Error("disparity needs a stereo pair with a non-zero baseline");
  cv::Mat1f d(registered_mm.size(), 0.0f);
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x)
      if (registered_mm(y, x) > 0) d(y, x) = static_cast<float>(fb / registered_mm(y, x));
  return d;
}

}  // namespace rigcal
