#include "solver/staged/rig_geometry.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>

#include "io/error.h"
#include "io/rectification.h"
#include "residuals/rigid.h"

namespace rigcal {

std::vector<cv::Point3d> BoardObjectPoints(const BoardSpec& board) {
  std::vector<cv::Point3d> pts;
  for (const auto& p : board.Corners()) pts.emplace_back(p.x(), p.y(), p.z());
  return pts;
}

std::vector<cv::Point2d> ToCvPoints(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<cv::Point2d> out;
  for (const auto& p : pts) out.emplace_back(p.x(), p.y());
  return out;
}

Eigen::Matrix4d TransformFromCv(const cv::Mat& R_in, const cv::Mat& t_in) {
  cv::Mat R, t;
  R_in.convertTo(R, CV_64F);
  t_in.convertTo(t, CV_64F);
  if (R.total() == 3) cv::Rodrigues(R.clone(), R);
  Eigen::Matrix3d Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  return MakeTransform(Re, Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)));
}

Camera CameraFromCv(CameraModelType model, cv::Size size, const cv::Mat& K_in, const cv::Mat& D_in) {
  cv::Mat K, D;
  K_in.convertTo(K, CV_64F);
  D_in.convertTo(D, CV_64F);
  std::vector<double> dist(D.begin<double>(), D.end<double>());
  dist.resize(NumDistortion(model), 0.0);
  Camera c = Camera::Make(model, size.width, size.height, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                          K.at<double>(1, 2), dist);
  for (double p : c.params)
    if (!std::isfinite(p)) throw std::runtime_error("non-finite intrinsics");
  if (!(c.fx() > 0) || !(c.fy() > 0)) throw std::runtime_error("non-positive focal length");
  return c;
}

void Table1Geometry(const RigCalibration& calib, const CalibrationInput& in, Table1Row* row) {
  if (!calib.Has("right")) return;
  const Rectification rect = ComputeRectification(calib);
  const Camera& left = calib.cameras.at("left");
  const Camera& right = calib.cameras.at("right");
  // Eq. 6: mean |y_L - y_R| of corners after rectification.
  double sum = 0;
  int n = 0;
  for (const auto& s : in.StemsWith({"left", "right"})) {
    const auto& a = in.Find("left", s)->points;
    const auto& b = in.Find("right", s)->points;
    for (size_t i = 0; i < a.size(); ++i) {
      Eigen::Vector2d pa, pb;
      if (!RectifyPoint(left, rect.R1, rect.P1, a[i], &pa) || !RectifyPoint(right, rect.R2, rect.P2, b[i], &pb)) continue;
      sum += std::abs(pa.y() - pb.y());
      ++n;
    }
  }
  row->delta_y = n ? sum / n : NAN;
  if (!calib.Has("ir")) return;
  // Eq. 7: corners triangulated by the rectified stereo pair (Eq. 1), reprojected into IR.
  const Camera& ir = calib.cameras.at("ir");
  Eigen::Matrix3d R1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R1(i, j) = rect.R1.at<double>(i, j);
  const Eigen::Matrix4d T_ir_rect = InverseTransform(*calib.T_left_ir) * MakeTransform(R1.transpose(), Eigen::Vector3d::Zero());
  const double f = rect.P1.at<double>(0, 0), fy = rect.P1.at<double>(1, 1), cx = rect.P1.at<double>(0, 2), cy = rect.P1.at<double>(1, 2);
  const double fB = -rect.P2.at<double>(0, 3);  // P2(0, 3) = -f B
  sum = 0;
  n = 0;
  for (const auto& s : in.StemsWith({"left", "right", "ir"})) {
    const auto& a = in.Find("left", s)->points;
    const auto& b = in.Find("right", s)->points;
    const auto& c = in.Find("ir", s)->points;
    for (size_t i = 0; i < a.size(); ++i) {
      Eigen::Vector2d pa, pb, pi;
      if (!RectifyPoint(left, rect.R1, rect.P1, a[i], &pa) || !RectifyPoint(right, rect.R2, rect.P2, b[i], &pb)) continue;
      const double disparity = pa.x() - pb.x();
      if (!(disparity > 0)) continue;
      const double Z = fB / disparity;
      const Eigen::Vector3d X_rect(Z * (pa.x() - cx) / f, Z * (pa.y() - cy) / fy, Z);
      if (!ir.Project(ApplyTransform(T_ir_rect, X_rect), &pi)) continue;
      sum += (pi - c[i]).norm();
      ++n;
    }
  }
  row->delta_lri = n ? sum / n : NAN;
}

bool BoardPoseFromCorners(const Camera& cam, const BoardSpec& board, const std::vector<Eigen::Vector2d>& pts,
                          Eigen::Matrix4d* T_cam_board) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> norm;
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector3d ray;
    if (!cam.Unproject(pts[i], &ray)) continue;
    const Eigen::Vector3d X = board.Corner(static_cast<int>(i));
    obj.emplace_back(X.x(), X.y(), X.z());
    norm.emplace_back(ray.x(), ray.y());
  }
  if (obj.size() < 6) return false;
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(obj, norm, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) return false;
  } catch (const cv::Exception&) {
    return false;
  }
  if (!cv::checkRange(rvec) || !cv::checkRange(tvec)) return false;
  *T_cam_board = TransformFromCv(rvec, tvec);
  return (*T_cam_board)(2, 3) > 0;
}

void CheckViewsAgree(const std::string& name, const std::vector<Eigen::Matrix3d>& R_views, const Eigen::Matrix3d& R_mean) {
  if (R_views.size() < 3) return;
  std::vector<double> deg;
  for (const auto& R : R_views) deg.push_back(Eigen::AngleAxisd(R_mean.transpose() * R).angle() * 180 / M_PI);
  std::nth_element(deg.begin(), deg.begin() + deg.size() / 2, deg.end());
  const double median = deg[deg.size() / 2];
  if (median > kMaxViewDisagreementDeg) {
    std::ostringstream m;
    m.precision(3);
    m << "left-" << name << ": the views' transforms from the two cameras' board poses disagree (median " << median
      << " deg from their mean over " << R_views.size() << " views): the corners of one camera are not in the board's order "
      << "of the other's (reversed or rotated by another detector?) or not of the same board; check corners.yaml";
    throw Error(m.str());
  }
}

Eigen::Matrix4d RigFromBoardPoses(const CalibrationInput& in, const Camera& left, const std::string& name, const Camera& cam,
                                  const std::vector<std::string>& views, double* rms, std::vector<std::string>* used) {
  const BoardSpec& board = in.spec.board;
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  std::vector<double> t_views[3];
  std::vector<Eigen::Matrix4d> T_left_board;
  std::vector<Eigen::Matrix3d> R_views;
  used->clear();
  for (const auto& s : views) {
    Eigen::Matrix4d T_lb, T_ib;
    if (!BoardPoseFromCorners(left, board, in.Find("left", s)->points, &T_lb) ||
        !BoardPoseFromCorners(cam, board, in.Find(name, s)->points, &T_ib))
      continue;
    const Eigen::Matrix4d T_li = T_lb * InverseTransform(T_ib);
    Eigen::Quaterniond q(Eigen::Matrix3d(T_li.topLeftCorner<3, 3>()));
    Eigen::Vector4d qv(q.w(), q.x(), q.y(), q.z());
    if (q_sum.dot(qv) < 0) qv = -qv;
    q_sum += qv;
    for (int k = 0; k < 3; ++k) t_views[k].push_back(T_li(k, 3));
    R_views.push_back(T_li.topLeftCorner<3, 3>());
    T_left_board.push_back(T_lb);
    used->push_back(s);
  }
  if (used->empty()) return Eigen::Matrix4d::Identity();
  q_sum.normalize();
  // The translation's median, not its mean: one view with a flipped PnP pose must not move the start.
  Eigen::Vector3d t;
  for (int k = 0; k < 3; ++k) {
    std::nth_element(t_views[k].begin(), t_views[k].begin() + t_views[k].size() / 2, t_views[k].end());
    t(k) = t_views[k][t_views[k].size() / 2];
  }
  const Eigen::Matrix4d T = MakeTransform(Eigen::Quaterniond(q_sum(0), q_sum(1), q_sum(2), q_sum(3)).toRotationMatrix(), t);
  CheckViewsAgree(name, R_views, T.topLeftCorner<3, 3>());
  double sq = 0;
  int n = 0;
  for (size_t v = 0; v < used->size(); ++v) {
    const auto& pts = in.Find(name, (*used)[v])->points;
    const Eigen::Matrix4d T_ib = InverseTransform(T) * T_left_board[v];
    for (int i = 0; i < board.NumCorners(); ++i) {
      Eigen::Vector2d px;
      if (!cam.Project(ApplyTransform(T_ib, board.Corner(i)), &px)) continue;
      sq += (px - pts[i]).squaredNorm(), ++n;
    }
  }
  *rms = n ? std::sqrt(sq / n) : NAN;
  return T;
}

}  // namespace rigcal
