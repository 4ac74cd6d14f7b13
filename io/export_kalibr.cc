// `kalibr`: camchain.yaml as Kalibr writes it: cam0 = left, cam1 = right, cam2 = ir (cam1 = ir when
// there is no right camera); `camera_model: pinhole` with `distortion_model: equidistant` (fisheye,
// k1..k4) or `radtan` (k1 k2 p1 p2); `T_cn_cnm1` maps points of the previous camera into this one
// (p_cn = T p_cn-1), translation in METRES; `intrinsics: [fu, fv, pu, pv]`; `resolution: [w, h]`.
// radtan has no k3: a non-zero k3 is refitted into k1 k2 p1 p2 over the image (io/distortion_refit.h)
// and the projection difference left is said.
#include <iomanip>
#include <optional>
#include <sstream>

#include "io/distortion_refit.h"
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
      std::optional<DistortionRefit> refit;
      if (!fisheye && d.size() == 5) {
        if (d[4] != 0) {
          // Dropping k3 moved the default rig's IR projection by 0.15 px RMS; refitted, what is left is printed.
          refit = RefitWithoutK3(cam);
          d = refit->camera.Distortion();
          if (notes) {
            std::ostringstream m;
            m << std::setprecision(3) << order[i] << ": k3 = " << cam.Distortion()[4]
              << " refitted into radtan's k1 k2 p1 p2 (and fx fy cx cy) over the image (Kalibr has no k3): projection difference RMS "
              << refit->rms_px << " px, max " << refit->max_px << " px";
            notes->push_back(m.str());
          }
        }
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
        << "  intrinsics: [" << NumList(refit ? std::vector<double>{refit->camera.fx(), refit->camera.fy(), refit->camera.cx(), refit->camera.cy()}
                                              : std::vector<double>{cam.fx(), cam.fy(), cam.cx(), cam.cy()}) << "]\n"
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
