// `orbslam3`: ORB-SLAM3's settings files (File.version "1.0", read by ORB-SLAM3 with cv::FileStorage).
// stereo.yaml: the stereo pair, `Camera.type` KannalaBrandt8 (fisheye, k1..k4) or PinHole (k1 k2 p1
// p2, k3 when non-zero); `Stereo.T_c1_c2` maps RIGHT-camera points into the LEFT camera (p_c1 = T
// p_c2, rigcal's T_left_right) with the translation in METRES; the overlapping areas span the whole
// image. rgbd.yaml (rigs with a depth sensor): the rectified left camera (P1, no distortion) with
// `RGBD.DepthMapFactor` 1000, for depth maps registered by `rigcal register` (mm, 16 bit) into that
// view; `Stereo.b` is the left-to-depth-sensor distance in metres (ORB-SLAM3's close/far threshold).
#include <sstream>

#include "io/error.h"
#include "io/export_format.h"
#include "io/rectification.h"

namespace rigcal {
namespace {

void CameraKeys(std::ostringstream& s, int index, const Camera& cam) {
  const std::string p = "Camera" + std::to_string(index) + ".";
  s << p << "fx: " << Num(cam.fx()) << "\n" << p << "fy: " << Num(cam.fy()) << "\n" << p << "cx: " << Num(cam.cx()) << "\n"
    << p << "cy: " << Num(cam.cy()) << "\n";
  const std::vector<double> d = cam.Distortion();
  if (cam.model == CameraModelType::kFisheye) {
    for (int k = 0; k < 4; ++k) s << p << "k" << k + 1 << ": " << Num(d[k]) << "\n";
  } else {
    s << p << "k1: " << Num(d[0]) << "\n" << p << "k2: " << Num(d[1]) << "\n" << p << "p1: " << Num(d[2]) << "\n" << p
      << "p2: " << Num(d[3]) << "\n";
    if (d.size() > 4 && d[4] != 0) s << p << "k3: " << Num(d[4]) << "\n";
  }
}

std::string Matrix(const Eigen::Matrix4d& T) {
  std::ostringstream s;
  s << "!!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  data: [";
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) s << (r || k ? ", " : "") << Num(k == 3 && r < 3 ? T(r, k) * 1e-3 : T(r, k));
  return s.str() + "]\n";
}

class OrbSlam3Export : public ExportFormat {
 public:
  std::string Name() const override { return "orbslam3"; }
  std::string Description() const override {
    return "ORB-SLAM3 settings: stereo.yaml (KannalaBrandt8 / PinHole, T_c1_c2 right to left in metres), rgbd.yaml";
  }
  std::map<std::string, std::string> Files(const RigCalibration& c, std::vector<std::string>*) const override {
    if (!c.Has("left") || !c.Has("right") || !c.T_left_right) throw Error("the orbslam3 format needs a left and a right camera");
    const Camera& l = c.cameras.at("left");
    const Camera& r = c.cameras.at("right");
    if (l.model != r.model || l.width != r.width || l.height != r.height)
      throw Error("the orbslam3 format needs both stereo cameras of one model and size");
    std::map<std::string, std::string> files;
    std::ostringstream s;
    s << "%YAML:1.0\n# ORB-SLAM3 stereo settings written by rigcal export (docs/export.md)\nFile.version: \"1.0\"\n"
      << "Camera.type: \"" << (l.model == CameraModelType::kFisheye ? "KannalaBrandt8" : "PinHole") << "\"\n";
    CameraKeys(s, 1, l);
    CameraKeys(s, 2, r);
    s << "Stereo.T_c1_c2: " << Matrix(*c.T_left_right);
    if (l.model == CameraModelType::kFisheye)
      s << "Camera1.overlappingBegin: 0\nCamera1.overlappingEnd: " << l.width - 1 << "\nCamera2.overlappingBegin: 0\n"
        << "Camera2.overlappingEnd: " << r.width - 1 << "\n";
    s << "Camera.width: " << l.width << "\nCamera.height: " << l.height << "\nCamera.fps: 30\nCamera.RGB: 1\nStereo.ThDepth: 40.0\n";
    files["stereo.yaml"] = s.str();
    if (c.depth && c.T_left_ir) {
      const Rectification rect = ComputeRectification(c);
      std::ostringstream d;
      d << "%YAML:1.0\n# ORB-SLAM3 RGB-D settings written by rigcal export: the rectified left camera with depth from\n"
        << "# `rigcal register` (millimetres, 16 bit) in that view (docs/export.md)\nFile.version: \"1.0\"\n"
        << "Camera.type: \"PinHole\"\n"
        << "Camera1.fx: " << Num(rect.P1.at<double>(0, 0)) << "\nCamera1.fy: " << Num(rect.P1.at<double>(1, 1)) << "\n"
        << "Camera1.cx: " << Num(rect.P1.at<double>(0, 2)) << "\nCamera1.cy: " << Num(rect.P1.at<double>(1, 2)) << "\n"
        << "Camera1.k1: 0\nCamera1.k2: 0\nCamera1.p1: 0\nCamera1.p2: 0\n"
        << "Camera.width: " << rect.size.width << "\nCamera.height: " << rect.size.height << "\nCamera.fps: 30\nCamera.RGB: 1\n"
        << "Stereo.ThDepth: 40.0\nStereo.b: " << Num(c.T_left_ir->block<3, 1>(0, 3).norm() * 1e-3) << "\n"
        << "RGBD.DepthMapFactor: 1000.0\n";
      files["rgbd.yaml"] = d.str();
    }
    return files;
  }
};

}  // namespace

std::unique_ptr<ExportFormat> MakeOrbSlam3Export() { return std::make_unique<OrbSlam3Export>(); }

}  // namespace rigcal
