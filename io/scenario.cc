#include "io/scenario.h"

#include <cmath>

#include "io/error.h"
#include "io/yaml_util.h"
#include "residuals/rigid.h"

namespace rigcal {

namespace {

Camera ReadScenarioCamera(const cv::FileNode& n, const std::string& file, const std::string& where) {
  CheckKeys(n, {"model", "width", "height", "fx", "fy", "cx", "cy", "distortion", "images"}, file, where + ".");
  CameraModelType model;
  const std::string name = ReadStringOr(n["model"], "", file, where + ".model");
  if (!ParseCameraModel(name, &model))
    throw Error(file, "'" + where + ".model' is '" + name + "': unknown camera model (fisheye or pinhole)");
  const std::vector<double> dist =
      ReadNumbers(n["distortion"], NumDistortion(model), file, where + ".distortion");
  Camera cam = Camera::Make(model, ReadInt(n["width"], file, where + ".width", 1, kMaxImageSide),
                            ReadInt(n["height"], file, where + ".height", 1, kMaxImageSide),
                            ReadNumber(n["fx"], file, where + ".fx"), ReadNumber(n["fy"], file, where + ".fy"),
                            ReadNumber(n["cx"], file, where + ".cx"), ReadNumber(n["cy"], file, where + ".cy"), dist);
  const std::string problem = cam.Validate();
  if (!problem.empty()) throw Error(file, "'" + where + "': " + problem);
  if (cam.width <= 0 || cam.height <= 0) throw Error(file, "'" + where + "' needs a positive width and height");
  return cam;
}

Eigen::Matrix4d ReadScenarioTransform(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (n.empty() || !n.isMap()) throw Error(file, "missing map '" + key + "'");
  CheckKeys(n, {"axis_angle_deg", "translation_mm"}, file, key + ".");
  const std::vector<double> aa = ReadNumbers(n["axis_angle_deg"], 3, file, key + ".axis_angle_deg");
  const std::vector<double> t = ReadNumbers(n["translation_mm"], 3, file, key + ".translation_mm");
  return MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(aa[0], aa[1], aa[2]) * M_PI / 180.0),
                       Eigen::Vector3d(t[0], t[1], t[2]));
}

void ReadRange(const cv::FileNode& n, const std::string& file, const std::string& key, double* lo, double* hi) {
  if (n.empty()) return;
  const std::vector<double> r = ReadNumbers(n, 2, file, key);
  if (!(r[0] > 0) || !(r[1] >= r[0])) throw Error(file, "'" + key + "' must be [low, high] with 0 < low <= high");
  *lo = r[0];
  *hi = r[1];
}

void ReadSphereFrames(const cv::FileNode& n, const std::string& path, Scenario* sc) {
  if (n.empty()) return;
  CheckKeys(n, {"count", "radius_mm", "layout", "distance_mm", "side_mm", "distance_mm_range", "outline_points", "outline_noise_px"},
            path, "sphere_frames.");
  SphereFrameSettings& s = sc->sphere_frames;
  s.count = ReadIntOr(n["count"], s.count, path, "sphere_frames.count", 0, kMaxFrames);
  s.radius_mm = ReadNumberOr(n["radius_mm"], s.radius_mm, path, "sphere_frames.radius_mm");
  if (!(s.radius_mm > 0)) throw Error(path, "'sphere_frames.radius_mm' must be positive");
  s.layout = ReadStringOr(n["layout"], s.layout, path, "sphere_frames.layout");
  if (s.layout != "cube" && s.layout != "random")
    throw Error(path, "'sphere_frames.layout' is '" + s.layout + "', expected cube or random");
  s.distance_mm = ReadNumberOr(n["distance_mm"], s.distance_mm, path, "sphere_frames.distance_mm");
  s.side_mm = ReadNumberOr(n["side_mm"], s.side_mm, path, "sphere_frames.side_mm");
  if (!(s.side_mm >= 0) || !(s.distance_mm - 0.5 * s.side_mm > 2 * s.radius_mm))
    throw Error(path, "'sphere_frames': the cube (distance_mm, side_mm) must lie ahead of the camera by more than the ball's diameter");
  ReadRange(n["distance_mm_range"], path, "sphere_frames.distance_mm_range", &s.min_mm, &s.max_mm);
  s.outline_points = ReadIntOr(n["outline_points"], s.outline_points, path, "sphere_frames.outline_points", 5, 100000);
  s.outline_noise_px = ReadNumberOr(n["outline_noise_px"], s.outline_noise_px, path, "sphere_frames.outline_noise_px");
  if (s.count > 0 && !sc->rig.depth) throw Error(path, "'sphere_frames' needs 'depth' (the ball's surface is seen in the depth map)");
}

void ReadSceneFrames(const cv::FileNode& n, const std::string& path, Scenario* sc) {
  if (n.empty()) return;
  CheckKeys(n, {"count", "distance_mm", "objects", "dark_share"}, path, "scene_frames.");
  SceneFrameSettings& s = sc->scene_frames;
  s.count = ReadIntOr(n["count"], s.count, path, "scene_frames.count", 0, kMaxFrames);
  ReadRange(n["distance_mm"], path, "scene_frames.distance_mm", &s.min_mm, &s.max_mm);
  if (!(s.min_mm >= 200) || !(s.max_mm >= 2 * s.min_mm))
    throw Error(path, "'scene_frames.distance_mm' must be [near, far] with near >= 200 mm and far at least twice near");
  s.objects = ReadIntOr(n["objects"], s.objects, path, "scene_frames.objects", 0, 50);
  s.dark_share = ReadNumberOr(n["dark_share"], s.dark_share, path, "scene_frames.dark_share");
  if (!(s.dark_share >= 0 && s.dark_share <= 1)) throw Error(path, "'scene_frames.dark_share' must be in 0..1");
  if (s.count > 0 && (!sc->rig.depth || !sc->rig.Has("right") || !sc->rig.Has("ir")))
    throw Error(path, "'scene_frames' needs a stereo pair (left, right) and a depth sensor (ir, depth)");
  if (s.count > 0 && sc->level != SimulationLevel::kImage) throw Error(path, "'scene_frames' are rendered: they need 'level: image'");
}

}  // namespace

Scenario ReadScenario(const std::string& path) {
  return GuardFileNodes(path, "scenario file", [&] {
    cv::FileStorage fs = OpenForReading(path, "scenario file");
    const cv::FileNode root = fs.root();
    CheckKeys(root, {"name", "level", "board", "cameras", "T_left_right", "T_left_ir", "depth", "board_frames",
                     "wall_frames", "sphere_frames", "scene_frames", "image", "observations", "inconsistent_frames"},
              path, "");
    Scenario sc;
    sc.path = path;
    sc.name = ReadStringOr(root["name"], "unnamed", path, "name");
    const std::string level = ReadStringOr(root["level"], "image", path, "level");
    if (level == "image") {
      sc.level = SimulationLevel::kImage;
    } else if (level == "observations") {
      sc.level = SimulationLevel::kObservations;
    } else {
      throw Error(path, "'level' is '" + level + "', expected image or observations");
    }

    const cv::FileNode b = root["board"];
    if (b.empty() || !b.isMap()) throw Error(path, "missing map 'board'");
    CheckKeys(b, {"cols", "rows", "square_mm", "margin_mm", "panel_mm", "inverted"}, path, "board.");
    sc.board.cols = ReadInt(b["cols"], path, "board.cols", 2, kMaxBoardSide);
    sc.board.rows = ReadInt(b["rows"], path, "board.rows", 2, kMaxBoardSide);
    sc.board.square_mm = ReadNumber(b["square_mm"], path, "board.square_mm");
    sc.board.margin_mm = ReadNumberOr(b["margin_mm"], sc.board.square_mm, path, "board.margin_mm");
    const std::string bp = sc.board.Validate();
    if (!bp.empty()) throw Error(path, bp);
    if (!b["panel_mm"].empty()) {
      const std::vector<double> pv = ReadNumbers(b["panel_mm"], 4, path, "board.panel_mm");
      for (int k = 0; k < 4; ++k) {
        if (!(pv[k] >= 0 && pv[k] < 1e4)) throw Error(path, "'board.panel_mm' must be 4 numbers in 0..10000 (left, right, top, bottom)");
        sc.depth.panel_mm[k] = pv[k];
      }
    }
    if (!b["inverted"].empty()) sc.image.inverted = ReadIntOr(b["inverted"], 0, path, "board.inverted", 0, 1) == 1;

    const cv::FileNode c = root["cameras"];
    if (c.empty() || !c.isMap()) throw Error(path, "missing map 'cameras'");
    CheckKeys(c, {"left", "right", "ir"}, path, "cameras.");
    for (const std::string& name : c.keys()) {
      sc.rig.cameras[name] = ReadScenarioCamera(c[name], path, "cameras." + name);
      if (c[name]["images"].empty()) continue;
      const cv::FileNode im = c[name]["images"];
      const std::string text = im.isString() ? static_cast<std::string>(im) : im.isInt() ? std::to_string(static_cast<int>(im)) : "";
      if (text != "true" && text != "false" && text != "1" && text != "0")
        throw Error(path, "'cameras." + name + ".images' must be true or false");
      const bool images = text == "true" || text == "1";
      if (!images && name != "ir") throw Error(path, "'cameras." + name + ".images' can be false only for ir (a depth-only sensor)");
      if (name == "ir") sc.ir_images = images;
    }
    if (!sc.rig.Has("left")) throw Error(path, "the rig needs a 'left' camera");
    if (sc.rig.Has("right")) sc.rig.T_left_right = ReadScenarioTransform(root["T_left_right"], path, "T_left_right");
    if (sc.rig.Has("ir")) sc.rig.T_left_ir = ReadScenarioTransform(root["T_left_ir"], path, "T_left_ir");

    const cv::FileNode d = root["depth"];
    if (!d.empty()) {
      if (!sc.rig.Has("ir")) throw Error(path, "'depth' needs an 'ir' camera");
      CheckKeys(d, {"unit_mm", "shift_u", "shift_v", "W", "pattern", "range_mm", "noise_mm", "noise_mm_at_1m",
                    "hole_fraction", "edge_dropout_px", "background_mm", "model", "encoding", "invalid", "c0", "c1",
                    "alpha", "mu", "eta_mm", "noise_disparity", "dead_right_columns"},
                path, "depth.");
      DepthCalibration dc;
      dc.measurement.unit_mm = ReadNumberOr(d["unit_mm"], 1.0, path, "depth.unit_mm");
      if (!(dc.measurement.unit_mm > 0)) throw Error(path, "'depth.unit_mm' must be positive");
      const std::string enc = ReadStringOr(d["encoding"], "depth_mm", path, "depth.encoding");
      if (!ParseDepthEncoding(enc, &dc.measurement.encoding))
        throw Error(path, "'depth.encoding' is '" + enc + "': unknown depth encoding (depth_mm or kinect_disparity)");
      dc.measurement.invalid = ReadIntOr(d["invalid"], 0, path, "depth.invalid", 0, 65535);
      dc.shift_u_px = ReadNumberOr(d["shift_u"], 0.0, path, "depth.shift_u");
      dc.shift_v_px = ReadNumberOr(d["shift_v"], 0.0, path, "depth.shift_v");
      dc.model = ReadStringOr(d["model"], "polynomial", path, "depth.model");
      const DepthModel* model = FindDepthModel(dc.model);
      if (!model) throw Error(path, "'depth.model' is '" + dc.model + "': not a depth model rigcal knows");
      if (!model->Supports(dc.measurement.encoding))
        throw Error(path, "'depth.model' " + dc.model + " does not work on " + enc + " depth");
      // The model's file parameters by their keys (residuals/depth_model.h, FileKeys), each with the
      // model's neutral value when absent.
      const std::vector<double> neutral = model->Identity(dc.measurement.encoding);
      dc.params.clear();
      for (const DepthParamKey& k : model->FileKeys(dc.measurement.encoding)) {
        const size_t at = dc.params.size();
        const int n = static_cast<int>(k.names.size());
        if (d[k.key].empty()) {
          dc.params.insert(dc.params.end(), neutral.begin() + at, neutral.begin() + at + n);
        } else if (n == 1) {
          dc.params.push_back(ReadNumber(d[k.key], path, "depth." + k.key));
        } else {
          const std::vector<double> v = ReadNumbers(d[k.key], n, path, "depth." + k.key);
          dc.params.insert(dc.params.end(), v.begin(), v.end());
        }
      }
      DepthSimulation& ds = sc.depth;
      const cv::FileNode p = d["pattern"];
      if (!p.empty()) {
        CheckKeys(p, {"constant", "radial", "saddle", "waves", "wave_period_px"}, path, "depth.pattern.");
        ds.pattern.constant = ReadNumberOr(p["constant"], 0.0, path, "depth.pattern.constant");
        ds.pattern.radial = ReadNumberOr(p["radial"], 0.0, path, "depth.pattern.radial");
        ds.pattern.saddle = ReadNumberOr(p["saddle"], 0.0, path, "depth.pattern.saddle");
        ds.pattern.waves = ReadNumberOr(p["waves"], 0.0, path, "depth.pattern.waves");
        ds.pattern.wave_period_px = ReadNumberOr(p["wave_period_px"], 160.0, path, "depth.pattern.wave_period_px");
        if (!(ds.pattern.wave_period_px > 0)) throw Error(path, "'depth.pattern.wave_period_px' must be positive");
      }
      ReadRange(d["range_mm"], path, "depth.range_mm", &ds.min_mm, &ds.max_mm);
      ds.noise_mm = ReadNumberOr(d["noise_mm"], 0.0, path, "depth.noise_mm");
      ds.noise_mm_at_1m = ReadNumberOr(d["noise_mm_at_1m"], 0.0, path, "depth.noise_mm_at_1m");
      ds.hole_fraction = ReadNumberOr(d["hole_fraction"], 0.0, path, "depth.hole_fraction");
      ds.edge_dropout_px = ReadIntOr(d["edge_dropout_px"], 0, path, "depth.edge_dropout_px", 0, 1000);
      ds.background_mm = ReadNumberOr(d["background_mm"], 3500.0, path, "depth.background_mm");
      ds.noise_disparity = ReadNumberOr(d["noise_disparity"], 0.0, path, "depth.noise_disparity");
      ds.dead_right_columns = ReadIntOr(d["dead_right_columns"], 0, path, "depth.dead_right_columns", 0, 1000);
      if (ds.noise_disparity < 0) throw Error(path, "'depth.noise_disparity' must not be negative");
      if (ds.noise_mm < 0 || ds.noise_mm_at_1m < 0) throw Error(path, "depth noise must not be negative");
      if (ds.hole_fraction < 0 || ds.hole_fraction >= 1) throw Error(path, "'depth.hole_fraction' must be in [0, 1)");
      if (ds.edge_dropout_px < 0) throw Error(path, "'depth.edge_dropout_px' must not be negative");
      const Camera& ir = sc.rig.cameras.at("ir");
      const bool any_pattern = ds.pattern.constant != 0 || ds.pattern.radial != 0 || ds.pattern.saddle != 0 || ds.pattern.waves != 0;
      if (any_pattern) dc.distortion_map = MakeDepthPattern(ds.pattern, ir.width, ir.height);
      else dc.distortion_map = cv::Mat1f::zeros(ir.height, ir.width);
      if (const std::string why = dc.Validate(); !why.empty()) throw Error(path, "'depth': " + why);
      sc.rig.depth = dc;
    }

    const cv::FileNode f = root["board_frames"];
    if (!f.empty()) {
      CheckKeys(f, {"layout", "count", "distance_mm", "max_tilt_deg", "max_roll_deg", "ir_fraction", "planes",
                    "viewpoints", "radius_mm", "spread_deg"},
                path, "board_frames.");
      BoardFrameSettings& bf = sc.board_frames;
      bf.layout = ReadStringOr(f["layout"], "random", path, "board_frames.layout");
      if (bf.layout != "random" && bf.layout != "hemisphere")
        throw Error(path, "'board_frames.layout' is '" + bf.layout + "', expected random or hemisphere");
      bf.count = ReadIntOr(f["count"], bf.count, path, "board_frames.count", 0, kMaxFrames);
      ReadRange(f["distance_mm"], path, "board_frames.distance_mm", &bf.min_mm, &bf.max_mm);
      bf.max_tilt_deg = ReadNumberOr(f["max_tilt_deg"], bf.max_tilt_deg, path, "board_frames.max_tilt_deg");
      bf.max_roll_deg = ReadNumberOr(f["max_roll_deg"], bf.max_roll_deg, path, "board_frames.max_roll_deg");
      bf.ir_fraction = ReadNumberOr(f["ir_fraction"], bf.ir_fraction, path, "board_frames.ir_fraction");
      bf.planes = ReadIntOr(f["planes"], bf.planes, path, "board_frames.planes", 1, 1000);
      bf.viewpoints = ReadIntOr(f["viewpoints"], bf.viewpoints, path, "board_frames.viewpoints", 1, 1000);
      bf.radius_mm = ReadNumberOr(f["radius_mm"], bf.radius_mm, path, "board_frames.radius_mm");
      bf.spread_deg = ReadNumberOr(f["spread_deg"], bf.spread_deg, path, "board_frames.spread_deg");
      if (bf.count < 0 || bf.planes < 1 || bf.viewpoints < 1) throw Error(path, "'board_frames' counts must be positive");
    }
    const cv::FileNode w = root["wall_frames"];
    if (!w.empty()) {
      CheckKeys(w, {"count", "distance_mm", "max_tilt_deg"}, path, "wall_frames.");
      sc.wall_frames.count = ReadIntOr(w["count"], 0, path, "wall_frames.count", 0, kMaxFrames);
      ReadRange(w["distance_mm"], path, "wall_frames.distance_mm", &sc.wall_frames.min_mm, &sc.wall_frames.max_mm);
      sc.wall_frames.max_tilt_deg = ReadNumberOr(w["max_tilt_deg"], 8.0, path, "wall_frames.max_tilt_deg");
      if (sc.wall_frames.count > 0 && !sc.rig.depth) throw Error(path, "'wall_frames' needs 'depth'");
    }
    ReadSphereFrames(root["sphere_frames"], path, &sc);
    ReadSceneFrames(root["scene_frames"], path, &sc);
    const cv::FileNode im = root["image"];
    if (!im.empty()) {
      CheckKeys(im, {"supersample", "blur_px", "noise_grey", "black", "white", "background", "panel", "ir_bits", "ir_scale", "ir_offset",
                     "ir_speckles"},
                path, "image.");
      ImageSettings& is = sc.image;
      is.supersample = ReadIntOr(im["supersample"], is.supersample, path, "image.supersample", 1, 16);
      is.blur_px = ReadNumberOr(im["blur_px"], is.blur_px, path, "image.blur_px");
      is.noise_grey = ReadNumberOr(im["noise_grey"], is.noise_grey, path, "image.noise_grey");
      is.black = ReadNumberOr(im["black"], is.black, path, "image.black");
      is.white = ReadNumberOr(im["white"], is.white, path, "image.white");
      is.background = ReadNumberOr(im["background"], is.background, path, "image.background");
      is.panel = ReadNumberOr(im["panel"], is.panel, path, "image.panel");
      is.ir_bits = ReadIntOr(im["ir_bits"], is.ir_bits, path, "image.ir_bits", 8, 16);
      if (is.ir_bits != 8 && is.ir_bits != 16) throw Error(path, "'image.ir_bits' must be 8 or 16");
      is.ir_scale = ReadNumberOr(im["ir_scale"], is.ir_scale, path, "image.ir_scale");
      is.ir_offset = ReadNumberOr(im["ir_offset"], is.ir_offset, path, "image.ir_offset");
      is.ir_speckles = ReadNumberOr(im["ir_speckles"], is.ir_speckles, path, "image.ir_speckles");
      if (!(is.ir_speckles >= 0 && is.ir_speckles < 0.1)) throw Error(path, "'image.ir_speckles' must be in [0, 0.1)");
      if (is.supersample < 1 || is.supersample > 16) throw Error(path, "'image.supersample' must be 1..16");
    }
    const cv::FileNode ob = root["observations"];
    if (!ob.empty()) {
      CheckKeys(ob, {"pixel_noise_px"}, path, "observations.");
      sc.pixel_noise_px = ReadNumberOr(ob["pixel_noise_px"], sc.pixel_noise_px, path, "observations.pixel_noise_px");
      if (sc.pixel_noise_px < 0) throw Error(path, "'observations.pixel_noise_px' must not be negative");
    }
    const cv::FileNode inc = root["inconsistent_frames"];
    if (!inc.empty()) {
      CheckKeys(inc, {"share", "kinds", "moved_mm"}, path, "inconsistent_frames.");
      InconsistentFrames& ic = sc.inconsistent;
      ic.share = ReadNumberOr(inc["share"], 0.0, path, "inconsistent_frames.share");
      if (!(ic.share >= 0 && ic.share <= 0.3)) throw Error(path, "'inconsistent_frames.share' must be in 0..0.3");
      if (!inc["kinds"].empty()) {
        if (!inc["kinds"].isSeq()) throw Error(path, "'inconsistent_frames.kinds' must be a list");
        ic.kinds.clear();
        for (const auto& k : inc["kinds"]) {
          const std::string kind = k.isString() ? k.string() : "";
          if (kind != "moved_depth" && kind != "right_pose" && kind != "foreground")
            throw Error(path, "'inconsistent_frames.kinds' has '" + kind + "', expected moved_depth, right_pose or foreground");
          ic.kinds.push_back(kind);
        }
      }
      ReadRange(inc["moved_mm"], path, "inconsistent_frames.moved_mm", &ic.moved_min_mm, &ic.moved_max_mm);
    }
    return sc;
  });
}

cv::Mat1f MakeDepthPattern(const DepthPattern& p, int width, int height) {
  cv::Mat1f D(height, width);
  const double half = 0.5 * width;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const double x = (u - 0.5 * (width - 1)) / half;
      const double y = (v - 0.5 * (height - 1)) / half;
      D(v, u) = static_cast<float>(p.constant + p.radial * (x * x + y * y) + p.saddle * x * y +
                                   p.waves * std::sin(2 * M_PI * u / p.wave_period_px) *
                                       std::cos(2 * M_PI * v / p.wave_period_px));
    }
  }
  const double rms = std::sqrt(cv::mean(D.mul(D))[0]);
  if (rms > 0) D *= 1.0 / rms;
  if (cv::mean(D)[0] < 0) D *= -1.0;
  return D;
}

}  // namespace rigcal
