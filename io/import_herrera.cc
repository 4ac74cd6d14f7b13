// `herrera`: the calibration file of Herrera et al.'s Kinect calibration toolbox (MATLAB), as its
// save_calib_yml writes it (OpenCV FileStorage YAML): rK1, rkc1 (the colour camera: Bouguet's pinhole
// model, which is OpenCV's k1 k2 p1 p2 k3), rsize1 (rows, cols, channels); dK, dkc (the depth camera in
// whose frame the disparity map lives); dR, dt with X_colour = dR X_depth + dt in METRES; dc, dc_alpha,
// dc_beta (the depth model: d_k = d + dc_beta(v, u) exp(dc_alpha[0] - dc_alpha[1] d), then
// z = 1 / (dc[1] d_k + dc[0]) m along the depth camera's axis). Pixels are 0-based in the toolbox as in
// OpenCV (its disparity2world takes u = 0..w-1).
//
// rigcal's rig: left = the colour camera, ir = the depth camera, depth model `herrera` (c0 = dc[0],
// c1 = dc[1], a0 = dc_alpha[0], a1 = dc_alpha[1], D = dc_beta), raw Kinect disparity with 2047 = none.
// The toolbox's depth camera distorts the normalised pixel to get the ray (get_dpoint_direction), the
// inverse of OpenCV's direction; a dkc that is not zero is refitted as OpenCV coefficients over the
// image (io/distortion_refit.h) and the projection difference that remains is in `notes`.
#include <cmath>
#include <sstream>

#include <opencv2/core.hpp>

#include "io/calibration_file.h"
#include "io/distortion_refit.h"
#include "io/error.h"
#include "io/import_format.h"
#include "io/yaml_util.h"
#include "residuals/rigid.h"

namespace rigcal {
namespace {

cv::Mat Required(const cv::FileStorage& fs, const std::string& file, const std::string& key, int rows, int cols) {
  if (fs[key].empty()) throw Error(file, "the key '" + key + "' is missing (Herrera's toolbox writes it with save_calib_yml)");
  cv::Mat m = ReadMatNode(fs[key], file, key);
  m.convertTo(m, CV_64F);
  if ((rows > 0 && m.rows != rows) || (cols > 0 && m.cols != cols) || m.empty())
    throw Error(file, "'" + key + "' is " + std::to_string(m.rows) + "x" + std::to_string(m.cols) + ", expected " +
                          (rows > 0 ? std::to_string(rows) : std::string("any")) + "x" + (cols > 0 ? std::to_string(cols) : std::string("any")));
  for (auto it = m.begin<double>(); it != m.end<double>(); ++it)
    if (!std::isfinite(*it)) throw Error(file, "'" + key + "' holds a value that is not a finite number");
  return m;
}

// [fx s cx; 0 fy cy; 0 0 1]; a skew is not modelled: refused when it matters (over 1e-6 of fx).
void CheckCameraMatrix(const cv::Mat& K, const std::string& file, const std::string& key) {
  if (std::abs(K.at<double>(0, 1)) > 1e-6 * std::abs(K.at<double>(0, 0)) || K.at<double>(1, 0) != 0 || K.at<double>(2, 0) != 0 ||
      K.at<double>(2, 1) != 0 || K.at<double>(2, 2) != 1)
    throw Error(file, "'" + key + "' is not [fx 0 cx; 0 fy cy; 0 0 1] (skew is not modelled)");
  if (!(K.at<double>(0, 0) > 0 && K.at<double>(1, 1) > 0)) throw Error(file, "'" + key + "' has a focal length that is not positive");
}

std::vector<double> Coefficients(const cv::Mat& kc) { return std::vector<double>(kc.begin<double>(), kc.end<double>()); }

class HerreraImport : public ImportFormat {
 public:
  std::string Name() const override { return "herrera"; }
  std::string Description() const override {
    return "calib.yml of Herrera et al.'s Kinect toolbox (save_calib_yml: rK1 rkc1 rsize1 dK dkc dR dt dc dc_alpha dc_beta)";
  }
  RigCalibration Read(const std::string& path, const ImportOptions&, std::vector<std::string>* notes) const override {
    const std::string file = FileBeside(path, "calib.yml");
    const cv::FileStorage fs = OpenForReading(file, "Herrera toolbox calibration");
    const cv::Mat rK = Required(fs, file, "rK1", 3, 3), rkc = Required(fs, file, "rkc1", 1, 5), rsize = Required(fs, file, "rsize1", 1, -1);
    const cv::Mat dK = Required(fs, file, "dK", 3, 3), dkc = Required(fs, file, "dkc", 1, 5);
    const cv::Mat dR = Required(fs, file, "dR", 3, 3), dt = Required(fs, file, "dt", -1, -1);
    const cv::Mat dc = Required(fs, file, "dc", 1, 2), alpha = Required(fs, file, "dc_alpha", 1, 2), beta = Required(fs, file, "dc_beta", -1, -1);
    if (dt.total() != 3) throw Error(file, "'dt' does not have 3 values");
    if (rsize.cols < 2) throw Error(file, "'rsize1' must give rows and cols of the colour image");
    CheckCameraMatrix(rK, file, "rK1");
    CheckCameraMatrix(dK, file, "dK");
    const int w = static_cast<int>(std::lround(rsize.at<double>(0, 1))), h = static_cast<int>(std::lround(rsize.at<double>(0, 0)));
    if (!(w >= 1 && w <= kMaxImageSide && h >= 1 && h <= kMaxImageSide)) throw Error(file, "'rsize1' is not an image size");
    if (!(beta.rows >= 1 && beta.rows <= kMaxImageSide && beta.cols >= 1 && beta.cols <= kMaxImageSide))
      throw Error(file, "'dc_beta' is not a depth image's size");

    RigCalibration calib;
    calib.cameras["left"] = Camera::Make(CameraModelType::kPinhole, w, h, rK.at<double>(0, 0), rK.at<double>(1, 1), rK.at<double>(0, 2),
                                         rK.at<double>(1, 2), Coefficients(rkc));
    // The depth image's size is dc_beta's (the toolbox's depth camera has no size key of its own).
    const std::vector<double> kd = Coefficients(dkc);
    Camera ir = Camera::Make(CameraModelType::kPinhole, beta.cols, beta.rows, dK.at<double>(0, 0), dK.at<double>(1, 1), dK.at<double>(0, 2),
                             dK.at<double>(1, 2), {0, 0, 0, 0, 0});
    bool any = false;
    for (double k : kd) any = any || k != 0.0;
    if (any) {
      const DistortionRefit fit = RefitInverseDistortion(ir, kd);
      ir = fit.camera;
      std::ostringstream s;
      s << "dkc (the toolbox's depth camera distorts pixels into rays) refitted as OpenCV coefficients over the image: "
        << "projection difference " << fit.rms_px << " px RMS, " << fit.max_px << " px at most";
      notes->push_back(s.str());
    }
    calib.cameras["ir"] = ir;
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) T(r, c) = dR.at<double>(r, c);
      T(r, 3) = dt.at<double>(r) * 1e3;  // metres -> mm
    }
    CheckRotation(T.block<3, 3>(0, 0), file, "dR");
    calib.T_left_ir = T;

    DepthCalibration depth;
    depth.measurement.encoding = DepthEncoding::kKinectDisparity;
    depth.measurement.invalid = 2047;
    depth.model = "herrera";
    depth.params = {dc.at<double>(0, 0), dc.at<double>(0, 1), alpha.at<double>(0, 0), alpha.at<double>(0, 1)};
    beta.convertTo(depth.distortion_map, CV_32F);
    calib.depth = depth;
    calib.provenance["method"] = "imported (herrera)";
    calib.provenance["source"] = file;
    return Validated(calib, file);
  }
};

}  // namespace

std::unique_ptr<ImportFormat> MakeHerreraImport() { return std::make_unique<HerreraImport>(); }

}  // namespace rigcal
