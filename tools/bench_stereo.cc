// Benchmark: a corners-only stereo calibration, rigcal's whole `rigcal calibrate` command against
// OpenCV's own stereo calibration with the intrinsics refined (cv::fisheye::stereoCalibrate or
// cv::stereoCalibrate, each initialising the intrinsics itself), on the same corners, side by side in
// one run, and the RMS reprojection error each reaches. Prints figures; not a test.
//
// usage: bench_stereo DATASET [REPEAT]   (the dataset needs corners.yaml, e.g. from `rigcal detect`)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include <unistd.h>

#include <opencv2/calib3d.hpp>

#include "io/calibration_file.h"
#include "io/calibration_input.h"
#include "io/dataset.h"
#include "residuals/rigid.h"

using namespace rigcal;

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// RMS over both cameras and every corner of the views' reprojection: each view's board pose in left
// by PnP through the calibration's own model, then both cameras' projections.
double StereoRms(const RigCalibration& c, const CalibrationInput& in, const std::vector<std::string>& stems) {
  double sq = 0;
  int n = 0;
  const BoardSpec& board = in.spec.board;
  for (const auto& s : stems) {
    // The pose that minimises both cameras' error is what a calibration's RMS is about: refine it by
    // Gauss-Newton would need a solver; PnP in left is the common reference for both methods.
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> norm;
    const auto& lp = in.Find("left", s)->points;
    for (int i = 0; i < board.NumCorners(); ++i) {
      Eigen::Vector3d ray;
      if (!c.cameras.at("left").Unproject(lp[i], &ray)) continue;
      const Eigen::Vector3d X = board.Corner(i);
      obj.emplace_back(X.x(), X.y(), X.z());
      norm.emplace_back(ray.x(), ray.y());
    }
    cv::Mat rvec, tvec;
    if (obj.size() < 6 || !cv::solvePnP(obj, norm, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec)) continue;
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d Re;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) Re(r, k) = R.at<double>(r, k);
    const Eigen::Matrix4d T_left_board = MakeTransform(Re, Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
    for (const char* cam : {"left", "right"}) {
      const auto& pts = in.Find(cam, s)->points;
      const Eigen::Matrix4d T = c.CameraFromLeft(cam) * T_left_board;
      for (int i = 0; i < board.NumCorners(); ++i) {
        Eigen::Vector2d px;
        if (!c.cameras.at(cam).Project(ApplyTransform(T, board.Corner(i)), &px)) continue;
        sq += (px - pts[i]).squaredNorm(), ++n;
      }
    }
  }
  return n ? std::sqrt(sq / n) : NAN;
}

}  // namespace

int Run(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::cerr << "usage: bench_stereo DATASET [REPEAT]\n";
    return 2;
  }
  const std::string root = argv[1];
  const int repeat = argc > 2 ? std::stoi(argv[2]) : 3;
  const std::string rigcal = std::string(argv[0]).substr(0, std::string(argv[0]).rfind('/') + 1) + "rigcal";
  const Dataset ds = LoadDataset(root);  // image sizes from the images where dataset.yaml does not give them
  const CalibrationInput in = InputFromDataset(ds);
  const std::vector<std::string> stems = in.StemsWith({"left", "right"});
  const CameraModelType model = in.spec.cameras.at("left").model;
  const cv::Size size = in.image_sizes.at("left");
  std::vector<std::vector<cv::Point3d>> obj(stems.size());
  std::vector<std::vector<cv::Point2d>> a(stems.size()), b(stems.size());
  for (size_t v = 0; v < stems.size(); ++v) {
    for (int i = 0; i < in.spec.board.NumCorners(); ++i) {
      const Eigen::Vector3d X = in.spec.board.Corner(i);
      obj[v].emplace_back(X.x(), X.y(), X.z());
      a[v].emplace_back(in.Find("left", stems[v])->points[i].x(), in.Find("left", stems[v])->points[i].y());
      b[v].emplace_back(in.Find("right", stems[v])->points[i].x(), in.Find("right", stems[v])->points[i].y());
    }
  }
  std::printf("%s: %zu views x 2 cameras x %d corners, %s\n", root.c_str(), stems.size(), in.spec.board.NumCorners(),
              CameraModelName(model));
  // OpenCV, intrinsics refined (and initialised by OpenCV itself).
  double best_cv = 1e9, cv_rms = NAN;
  cv::Mat K1, D1, K2, D2, R, T;
  for (int r = 0; r < repeat; ++r) {
    K1.release(), D1.release(), K2.release(), D2.release();
    const cv::TermCriteria term(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12);
    const auto t0 = std::chrono::steady_clock::now();
    if (model == CameraModelType::kFisheye) {
      cv_rms = cv::fisheye::stereoCalibrate(obj, a, b, K1, D1, K2, D2, size, R, T,
                                            cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW, term);
    } else {
      std::vector<std::vector<cv::Point3f>> objf(obj.size());
      std::vector<std::vector<cv::Point2f>> af(a.size()), bf(b.size());
      for (size_t v = 0; v < obj.size(); ++v) {
        for (const auto& p : obj[v]) objf[v].emplace_back(p.x, p.y, p.z);
        for (const auto& p : a[v]) af[v].emplace_back(p.x, p.y);
        for (const auto& p : b[v]) bf[v].emplace_back(p.x, p.y);
      }
      cv::Mat E, F;
      cv_rms = cv::stereoCalibrate(objf, af, bf, K1, D1, K2, D2, size, R, T, E, F, 0, term);
    }
    best_cv = std::min(best_cv, Seconds(t0));
  }
  // rigcal's whole command (process start to files written), on its corner cache.
  double best_rc = 1e9;
  RigCalibration rc;
  const std::string out = "/tmp/bench_stereo_" + std::to_string(getpid()) + ".yaml";
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string cmd = rigcal + " calibrate " + root + " --out " + out + " > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "rigcal calibrate failed: " << cmd << "\n";
      return 1;
    }
    best_rc = std::min(best_rc, Seconds(t0));
  }
  rc = ReadCalibration(out);
  // The same RMS for both: each view's pose from left's corners, both cameras' reprojection.
  RigCalibration oc;
  auto camera = [&](const cv::Mat& K, const cv::Mat& D) {
    cv::Mat Kd, Dd;
    K.convertTo(Kd, CV_64F), D.convertTo(Dd, CV_64F);
    std::vector<double> d(Dd.begin<double>(), Dd.end<double>());
    return Camera::Make(model, size.width, size.height, Kd.at<double>(0, 0), Kd.at<double>(1, 1), Kd.at<double>(0, 2),
                        Kd.at<double>(1, 2), d);
  };
  oc.cameras["left"] = camera(K1, D1);
  oc.cameras["right"] = camera(K2, D2);
  cv::Mat Rd, Td;
  R.convertTo(Rd, CV_64F), T.convertTo(Td, CV_64F);
  Eigen::Matrix3d Re;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) Re(r, k) = Rd.at<double>(r, k);
  oc.T_left_right = InverseTransform(MakeTransform(Re, Eigen::Vector3d(Td.at<double>(0), Td.at<double>(1), Td.at<double>(2))));
  std::printf("%-52s %10s %14s %22s\n", "", "seconds", "own RMS [px]", "RMS, poses from left [px]");
  std::printf("%-52s %10.3f %14.4f %22.4f\n",
              model == CameraModelType::kFisheye ? "cv::fisheye::stereoCalibrate (intrinsics refined)" : "cv::stereoCalibrate (intrinsics refined)",
              best_cv, cv_rms, StereoRms(oc, in, stems));
  std::printf("%-52s %10.3f %14s %22.4f\n", "rigcal calibrate (whole command)", best_rc, "-", StereoRms(rc, in, stems));
  std::printf("ratio rigcal / OpenCV: %.2f (best of %d runs each)\n", best_rc / best_cv, repeat);
  std::remove(out.c_str());
  return 0;
}

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "bench_stereo: " << e.what() << "\n";
    return 1;
  }
}
