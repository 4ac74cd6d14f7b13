// `kalibr`: camchain.yaml as Kalibr writes it: cam0 = left, cam1 = right, cam2 = ir (cam1 = ir when
// there is no right camera); `camera_model: pinhole` with `distortion_model: equidistant` (fisheye,
// k1..k4) or `radtan` (k1 k2 p1 p2); `T_cn_cnm1` maps points of the previous camera into this one
// (p_cn = T p_cn-1), translation in METRES; `intrinsics: [fu, fv, pu, pv]`; `resolution: [w, h]`.
// radtan has no k3: a non-zero k3 is dropped and said so.
#include <sstream>

#include "io/error.h"
#include "io/export_format.h"
#include "residuals/rigid.h"

namespace rigcal {
namespace {

class KalibrExport : public ExportFormat {
 public:
  std::string Name() const override { return "kalibr"; }
  std::string Description() const override { return "camchain.yaml (cam0 left, cam1 right, cam2 ir; T_cn_cnm1 in metres)"; }
  std::map<std::string, std::string> Files(const RigCalibration& c, std::vector<std::string>* notes) const override {
    if (!c.Has("left")) throw Error("the kalibr format needs a left camera");
    std::vector<std::string> order = {"left"};
    for (const char* n : {"right", "ir"})
      if (c.Has(n)) order.push_back(n);
    std::ostringstream s;
    for (size_t i = 0; i < order.size(); ++i) {
      const Camera& cam = c.cameras.at(order[i]);
      std::vector<double> d = cam.Distortion();
      const bool fisheye = cam.model == CameraModelType::kFisheye;
      if (!fisheye && d.size() == 5) {
        if (d[4] != 0 && notes) notes->push_back(order[i] + ": k3 = " + Num(d[4]) + " dropped (Kalibr's radtan has k1 k2 p1 p2)");
        d.resize(4);
      }
      s << "cam" << i << ":\n";
      if (i > 0) {
        const Eigen::Matrix4d T = c.CameraFromLeft(order[i]) * InverseTransform(c.CameraFromLeft(order[i - 1]));
        s << "  T_cn_cnm1:\n";
        for (int r = 0; r < 4; ++r)
          s << "  - [" << Num(T(r, 0)) << ", " << Num(T(r, 1)) << ", " << Num(T(r, 2)) << ", " << Num(r < 3 ? T(r, 3) * 1e-3 : 1.0) << "]\n";
      }
      s << "  camera_model: pinhole\n"
        << "  intrinsics: [" << NumList({cam.fx(), cam.fy(), cam.cx(), cam.cy()}) << "]\n"
        << "  distortion_model: " << (fisheye ? "equidistant" : "radtan") << "\n"
        << "  distortion_coeffs: [" << NumList(d) << "]\n"
        << "  resolution: [" << cam.width << ", " << cam.height << "]\n"
        << "  rostopic: /" << order[i] << "/image_raw\n";
    }
    return {{"camchain.yaml", s.str()}};
  }
};

}  // namespace

std::unique_ptr<ExportFormat> MakeKalibrExport() { return std::make_unique<KalibrExport>(); }

}  // namespace rigcal
