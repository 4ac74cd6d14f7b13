#include "solver/staged/staged.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include <glog/logging.h>
#include <opencv2/calib3d.hpp>

#include "io/error.h"
#include "io/rectification.h"
#include "residuals/rigid.h"
#include "solver/staged/depth_only_start.h"
#include "solver/staged/rig_geometry.h"

namespace rigcal {

std::string StagedOptions::Validate() const {
  if (!stereo_model.empty() && stereo_model != "fisheye" && stereo_model != "pinhole")
    return "stereo model must be fisheye or pinhole";
  if (min_views < 3) return "min_views must be at least 3";
  if (!(outlier_view_factor > 1)) return "outlier_view_factor must be > 1";
  if (!(shift_step_px > 0) || !(shift_search_px > 0)) return "shift search range and step must be positive";
  if (wall_grid_px < 1) return "wall_grid_px must be >= 1";
  if (rectify_balance < 0 || rectify_balance > 1) return "rectify balance must be in [0, 1]";
  return "";
}

namespace {

// A failure of an OpenCV routine on some set of views (an exception or a non-finite result).
struct OpenCvFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// RMS reprojection error of one view through the shared camera model.
double ViewRms(const Camera& cam, const Eigen::Matrix4d& T_cam_board, const BoardSpec& board,
               const std::vector<Eigen::Vector2d>& pts) {
  double sq = 0;
  for (int i = 0; i < board.NumCorners(); ++i) {
    Eigen::Vector2d px;
    if (!cam.Project(ApplyTransform(T_cam_board, board.Corner(i)), &px)) return 1e9;
    sq += (px - pts[i]).squaredNorm();
  }
  return std::sqrt(sq / board.NumCorners());
}

// Runs `solve` (which returns per-view RMS, possibly empty) on `views`. A view that makes OpenCV
// fail is found by leaving views out one at a time and dropped; a view whose RMS is an outlier is
// dropped; the last call of `solve` is always on the returned views.
template <typename Solve>
std::vector<std::string> SolveDroppingBadViews(std::vector<std::string> views, Solve solve, const StagedOptions& o,
                                               const std::string& what, std::vector<std::string>* log) {
  for (int round = 0; round < 50; ++round) {
    if (static_cast<int>(views.size()) < o.min_views)
      throw Error(what + ": only " + std::to_string(views.size()) + " usable views, at least " +
                  std::to_string(o.min_views) + " are needed");
    std::vector<double> rms;
    try {
      rms = solve(views);
    } catch (const std::exception& e) {
      const std::string why = ShortOpenCvMessage(e.what());
      bool dropped = false;
      for (size_t i = 0; i < views.size() && !dropped; ++i) {
        std::vector<std::string> fewer = views;
        fewer.erase(fewer.begin() + i);
        if (static_cast<int>(fewer.size()) < o.min_views) break;
        try {
          solve(fewer);
        } catch (const std::exception&) {
          continue;
        }
        log->push_back(what + ": view " + views[i] + " makes OpenCV fail (" + why + "); dropped");
        views = fewer;
        dropped = true;
      }
      if (!dropped) throw Error(what + ": OpenCV fails on these views and no single view is to blame: " + why);
      continue;
    }
    if (rms.empty()) return views;
    std::vector<double> sorted = rms;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median = sorted[sorted.size() / 2];
    const size_t worst = std::max_element(rms.begin(), rms.end()) - rms.begin();
    if (rms[worst] > std::max(o.outlier_view_factor * median, 1.0)) {
      std::ostringstream s;
      s << what << ": view " << views[worst] << " has RMS " << rms[worst] << " px against a median of " << median
        << " px; dropped";
      log->push_back(s.str());
      views.erase(views.begin() + worst);
      continue;
    }
    return views;
  }
  throw Error(what + ": too many bad views");
}

struct MonoResult {
  Camera cam;
  double rms = 0;
  std::vector<std::string> views;
};

MonoResult CalibrateMono(const CalibrationInput& in, const std::string& camera, CameraModelType model,
                         const StagedOptions& o, std::vector<std::string>* log) {
  const BoardSpec& board = in.spec.board;
  const cv::Size size = in.image_sizes.at(camera);
  const std::vector<cv::Point3d> obj = BoardObjectPoints(board);
  MonoResult out;
  auto solve = [&](const std::vector<std::string>& views) {
    std::vector<std::vector<cv::Point3d>> objs(views.size(), obj);
    std::vector<std::vector<cv::Point2d>> imgs;
    for (const auto& s : views) imgs.push_back(ToCvPoints(in.Find(camera, s)->points));
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat K, D;
    const cv::TermCriteria term(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12);
    if (model == CameraModelType::kFisheye) {
      const int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW;
      out.rms = cv::fisheye::calibrate(objs, imgs, size, K, D, rvecs, tvecs, flags, term);
    } else {
      std::vector<std::vector<cv::Point3f>> objf(views.size());
      std::vector<std::vector<cv::Point2f>> imgf(views.size());
      for (size_t v = 0; v < views.size(); ++v) {
        for (const auto& p : obj) objf[v].emplace_back(p.x, p.y, p.z);
        for (const auto& p : imgs[v]) imgf[v].emplace_back(p.x, p.y);
      }
      out.rms = cv::calibrateCamera(objf, imgf, size, K, D, rvecs, tvecs, 0, term);
    }
    if (!std::isfinite(out.rms)) throw OpenCvFailure("non-finite RMS");
    out.cam = CameraFromCv(model, size, K, D);
    std::vector<double> rms;
    for (size_t v = 0; v < views.size(); ++v)
      rms.push_back(ViewRms(out.cam, TransformFromCv(rvecs[v], tvecs[v]), board, in.Find(camera, views[v])->points));
    return rms;
  };
  out.views = SolveDroppingBadViews(in.StemsWith({camera}), solve, o,
                                    camera + " (" + CameraModelName(model) + " calibrate)", log);
  return out;
}

// Rectified pixel of a detected corner: the camera's own ray, rotated by R, projected with P.
struct RigResult {
  RigCalibration calib;
  Rectification rect;
  Table1Row row;
  std::map<std::string, double> mono_rms;
  std::map<std::string, std::vector<std::string>> views;
};

RigResult CalibrateRig(const CalibrationInput& in, CameraModelType stereo_model, const StagedOptions& o,
                       std::vector<std::string>* log) {
  RigResult r;
  r.row.model = CameraModelName(stereo_model);
  const BoardSpec& board = in.spec.board;
  // A depth-only ir camera (no corners) starts from the depth maps after the left camera's poses.
  const bool has_right = in.HasCamera("right"), has_ir = in.HasCamera("ir") && !IsDepthOnly(in);
  const CameraModelType left_model = has_right ? stereo_model : (in.spec.cameras.at("left").model);

  MonoResult left = CalibrateMono(in, "left", left_model, o, log);
  r.calib.cameras["left"] = left.cam;
  r.mono_rms["left"] = left.rms;
  r.views["left"] = left.views;
  cv::Mat R1 = cv::Mat::eye(3, 3, CV_64F), P1;
  if (has_right) {
    MonoResult right = CalibrateMono(in, "right", stereo_model, o, log);
    r.calib.cameras["right"] = right.cam;
    r.mono_rms["right"] = right.rms;
    r.views["right"] = right.views;
    std::vector<std::string> both;
    std::set_intersection(left.views.begin(), left.views.end(), right.views.begin(), right.views.end(), std::back_inserter(both));
    {
      // stereoCalibrate returns a confident wrong pair (RMS 40 px, 177 deg) when one camera's corners
      // are in another order: the views' own transforms are checked to agree first.
      double rms = NAN;
      std::vector<std::string> used;
      RigFromBoardPoses(in, left.cam, "right", right.cam, both, &rms, &used);
    }
    const cv::Mat K1 = CvCameraMatrix(left.cam), D1 = CvDistortion(left.cam);
    const cv::Mat K2 = CvCameraMatrix(right.cam), D2 = CvDistortion(right.cam);
    const cv::Size size = in.image_sizes.at("left");
    cv::Mat R, T;
    auto solve = [&](const std::vector<std::string>& views) {
      const std::vector<cv::Point3d> obj = BoardObjectPoints(board);
      std::vector<std::vector<cv::Point3d>> objs(views.size(), obj);
      std::vector<std::vector<cv::Point2d>> a, b;
      for (const auto& s : views) a.push_back(ToCvPoints(in.Find("left", s)->points)), b.push_back(ToCvPoints(in.Find("right", s)->points));
      const cv::TermCriteria term(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12);
      if (stereo_model == CameraModelType::kFisheye) {
        cv::Mat k1 = K1.clone(), d1 = D1.clone(), k2 = K2.clone(), d2 = D2.clone();
        r.row.delta_lr = cv::fisheye::stereoCalibrate(objs, a, b, k1, d1, k2, d2, size, R, T,
                                                      cv::fisheye::CALIB_FIX_INTRINSIC, term);
      } else {
        std::vector<std::vector<cv::Point3f>> objf(views.size());
        std::vector<std::vector<cv::Point2f>> af(views.size()), bf(views.size());
        for (size_t v = 0; v < views.size(); ++v) {
          for (const auto& p : obj) objf[v].emplace_back(p.x, p.y, p.z);
          for (const auto& p : a[v]) af[v].emplace_back(p.x, p.y);
          for (const auto& p : b[v]) bf[v].emplace_back(p.x, p.y);
        }
        cv::Mat k1 = K1.clone(), d1 = D1.clone(), k2 = K2.clone(), d2 = D2.clone(), E, F;
        r.row.delta_lr = cv::stereoCalibrate(objf, af, bf, k1, d1, k2, d2, size, R, T, E, F, cv::CALIB_FIX_INTRINSIC, term);
      }
      if (!std::isfinite(r.row.delta_lr) || !cv::checkRange(R) || !cv::checkRange(T)) throw OpenCvFailure("non-finite stereo result");
      return std::vector<double>();
    };
    r.views["left-right"] = SolveDroppingBadViews(both, solve, o, "left-right (stereoCalibrate)", log);
    r.row.stereo_views = static_cast<int>(r.views["left-right"].size());
    r.calib.T_left_right = InverseTransform(TransformFromCv(R, T));  // OpenCV: p_right = R p_left + T

    r.rect = ComputeRectification(r.calib, o.rectify_balance, o.rectify_fov_scale);
    const Rectification& rect = r.rect;
    R1 = rect.R1;
    P1 = rect.P1;
  } else {
    // No stereo pair: the IR step runs against the left camera itself (rectification = identity).
    const Camera& c = left.cam;
    P1 = (cv::Mat_<double>(3, 4) << c.fx(), 0, c.cx(), 0, 0, c.fy(), c.cy(), 0, 0, 0, 1, 0);
  }

  if (has_ir && in.spec.cameras.at("ir").model != CameraModelType::kPinhole) {
    // OpenCV's stereoCalibrate against the rectified (pinhole) left camera needs a pinhole IR camera;
    // any other IR model starts from the board poses of both cameras (the joint refinement goes on).
    MonoResult ir = CalibrateMono(in, "ir", in.spec.cameras.at("ir").model, o, log);
    r.calib.cameras["ir"] = ir.cam;
    r.mono_rms["ir"] = ir.rms;
    r.views["ir"] = ir.views;
    std::vector<std::string> both;
    std::set_intersection(left.views.begin(), left.views.end(), ir.views.begin(), ir.views.end(), std::back_inserter(both));
    r.calib.T_left_ir = RigFromBoardPoses(in, left.cam, "ir", ir.cam, both, &r.row.delta_li, &r.views["left-ir"]);
    r.row.ir_views = static_cast<int>(r.views["left-ir"].size());
    if (r.row.ir_views < o.min_views)
      throw Error("left-ir (board poses): only " + std::to_string(r.row.ir_views) + " views with both poses, at least " +
                  std::to_string(o.min_views) + " are needed");
    log->push_back("rectified left-ir: the ir camera is " + std::string(CameraModelName(ir.cam.model)) +
                   ", so T_left_ir starts from the mean of the views' board poses, not stereoCalibrate");
  } else if (has_ir) {
    MonoResult ir = CalibrateMono(in, "ir", CameraModelType::kPinhole, o, log);
    r.calib.cameras["ir"] = ir.cam;
    r.mono_rms["ir"] = ir.rms;
    r.views["ir"] = ir.views;
    std::vector<std::string> both;
    std::set_intersection(left.views.begin(), left.views.end(), ir.views.begin(), ir.views.end(), std::back_inserter(both));
    {
      double rms = NAN;  // the corner orders of left and ir checked to agree, as for the stereo pair
      std::vector<std::string> used;
      RigFromBoardPoses(in, left.cam, "ir", ir.cam, both, &rms, &used);
    }
    const cv::Mat K_rect = P1(cv::Rect(0, 0, 3, 3)).clone();
    const cv::Mat K_ir = CvCameraMatrix(ir.cam), D_ir = CvDistortion(ir.cam);
    cv::Mat R, T;
    auto solve = [&](const std::vector<std::string>& views) {
      std::vector<std::vector<cv::Point3f>> objf;
      std::vector<std::vector<cv::Point2f>> a, b;
      for (const auto& s : views) {
        std::vector<cv::Point3f> o3;
        std::vector<cv::Point2f> pa, pb;
        const auto& lp = in.Find("left", s)->points;
        const auto& ip = in.Find("ir", s)->points;
        for (int i = 0; i < board.NumCorners(); ++i) {
          Eigen::Vector2d q;
          if (!RectifyPoint(left.cam, R1, P1, lp[i], &q)) continue;
          const Eigen::Vector3d X = board.Corner(i);
          o3.emplace_back(X.x(), X.y(), X.z());
          pa.emplace_back(q.x(), q.y());
          pb.emplace_back(ip[i].x(), ip[i].y());
        }
        if (o3.size() < 6) throw OpenCvFailure("view " + s + " has too few rectifiable left corners");
        objf.push_back(o3), a.push_back(pa), b.push_back(pb);
      }
      cv::Mat k1 = K_rect.clone(), d1 = cv::Mat::zeros(1, 5, CV_64F), k2 = K_ir.clone(), d2 = D_ir.clone(), E, F;
      const cv::TermCriteria term(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12);
      r.row.delta_li = cv::stereoCalibrate(objf, a, b, k1, d1, k2, d2, in.image_sizes.at("ir"), R, T, E, F,
                                           cv::CALIB_FIX_INTRINSIC, term);
      if (!std::isfinite(r.row.delta_li) || !cv::checkRange(R) || !cv::checkRange(T)) throw OpenCvFailure("non-finite IR result");
      return std::vector<double>();
    };
    r.views["left-ir"] = SolveDroppingBadViews(both, solve, o, "rectified left-ir (stereoCalibrate)", log);
    r.row.ir_views = static_cast<int>(r.views["left-ir"].size());
    // OpenCV: p_ir = R p_rect + T, and X_rect = R1 X_left (Eq. 4), so T_left_ir = T_left_rect T_rect_ir.
    Eigen::Matrix3d R1e;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R1e(i, j) = R1.at<double>(i, j);
    const Eigen::Matrix4d T_rect_left = MakeTransform(R1e, Eigen::Vector3d::Zero());
    const Eigen::Matrix4d T_ir_rect = TransformFromCv(R, T);
    r.calib.T_left_ir = InverseTransform(T_rect_left) * InverseTransform(T_ir_rect);

  }
  Table1Geometry(r.calib, in, &r.row);
  r.row.ok = true;
  return r;
}

}  // namespace

StagedResult RunStaged(const CalibrationInput& in, const StagedOptions& o) {
  const std::string problem = o.Validate();
  if (!problem.empty()) throw Error("staged options: " + problem);
  if (!in.HasCamera("left")) throw Error("the rig has no left camera");
  StagedResult res;
  const bool has_right = in.HasCamera("right");
  CameraModelType stereo_model = in.spec.cameras.at("left").model;
  if (!o.stereo_model.empty()) ParseCameraModel(o.stereo_model, &stereo_model);
  if (has_right && in.spec.cameras.at("right").model != in.spec.cameras.at("left").model && o.stereo_model.empty())
    throw Error("left and right use different models; choose one with the stereo model option");

  RigResult main = CalibrateRig(in, stereo_model, o, &res.log);
  res.calib = main.calib;
  if (has_right) res.rect = main.rect;
  res.table1.push_back(main.row);
  res.mono_rms_px = main.mono_rms;
  res.views = main.views;
  if (has_right && o.compare_models) {
    const CameraModelType other = stereo_model == CameraModelType::kFisheye ? CameraModelType::kPinhole : CameraModelType::kFisheye;
    std::vector<std::string> other_log;
    try {
      res.table1.push_back(CalibrateRig(in, other, o, &other_log).row);
    } catch (const std::exception& e) {
      Table1Row row;
      row.model = CameraModelName(other);
      row.problem = e.what();
      res.table1.push_back(row);
    }
    for (const auto& l : other_log) res.log.push_back("(Table 1 comparison, " + std::string(CameraModelName(other)) + ") " + l);
  }
  const Camera& left = res.calib.cameras.at("left");
  for (const auto& o2 : in.corners) {
    if (o2.camera != "left") continue;
    Eigen::Matrix4d T;
    if (BoardPoseFromCorners(left, in.spec.board, o2.points, &T)) res.T_left_board[o2.stem] = T;
    else res.log.push_back("left " + o2.stem + ": no board pose from its corners");
  }
  if (IsDepthOnly(in)) DepthOnlyStart(in, res.T_left_board, &res.calib, &res.log, &res.depth_disagreeing, &res.depth_worst_first);
  if (in.spec.has_depth) {
    DepthCalibration depth;
    depth.measurement = in.spec.depth;
    res.depth = EstimateDepthModel(in, res.calib, res.T_left_board, o, &depth, &res.log);
    res.calib.depth = depth;
  }
  res.calib.provenance["method"] = "staged (OpenCV, Rzeszotarski & Strumillo)";
  res.calib.provenance["source"] = in.source;
  return res;
}

}  // namespace rigcal
