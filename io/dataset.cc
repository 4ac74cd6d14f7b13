#include "io/dataset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/pgm.h"
#include "io/parallel.h"
#include "io/yaml_util.h"

namespace fs = std::filesystem;

namespace rigcal {

namespace {

std::string TypeName(const cv::Mat& m) {
  const std::string bits = m.depth() == CV_8U ? "8-bit" : m.depth() == CV_16U ? "16-bit" : "other-depth";
  const std::string ch = m.channels() == 1 ? "grey" : "colour";
  return bits + " " + ch;
}

}  // namespace

DatasetSpec ReadDatasetSpec(const std::string& path) {
  return GuardFileNodes(path, "dataset.yaml", [&] {
    cv::FileStorage store = OpenForReading(path, "a dataset folder needs dataset.yaml");
    const cv::FileNode root = store.root();
    if (!root.isMap()) throw Error(path, "top level is not a map");
    CheckKeys(root, {"board", "cameras", "depth", "sphere"}, path, "");
    DatasetSpec spec;

    const cv::FileNode b = root["board"];
    if (b.empty() || !b.isMap()) throw Error(path, "missing map 'board'");
    CheckKeys(b, {"type", "cols", "rows", "square_mm", "margin_mm"}, path, "board.");
    spec.board.type = b["type"].empty() ? "chessboard" : static_cast<std::string>(b["type"]);
    spec.board.cols = ReadInt(b["cols"], path, "board.cols", 2, kMaxBoardSide);
    spec.board.rows = ReadInt(b["rows"], path, "board.rows", 2, kMaxBoardSide);
    spec.board.square_mm = ReadNumber(b["square_mm"], path, "board.square_mm");
    if (!b["margin_mm"].empty()) spec.board.margin_mm = ReadNumber(b["margin_mm"], path, "board.margin_mm");
    const std::string board_problem = spec.board.Validate();
    if (!board_problem.empty()) throw Error(path, board_problem);

    const cv::FileNode c = root["cameras"];
    if (c.empty() || !c.isMap()) throw Error(path, "missing map 'cameras'");
    CheckKeys(c, {"left", "right", "ir"}, path, "cameras.");
    for (const std::string& name : c.keys()) {
      const cv::FileNode n = c[name];
      const std::string where = "cameras." + name;
      if (!n.isMap()) throw Error(path, "'" + where + "' is not a map");
      CheckKeys(n, {"model", "width", "height", "camera_matrix"}, path, where + ".");
      CameraSpec cam;
      const std::string model = n["model"].isString() ? static_cast<std::string>(n["model"]) : "";
      if (!ParseCameraModel(model, &cam.model))
        throw Error(path, "'" + where + ".model' is '" + model + "': unknown camera model (fisheye or pinhole)");
      cam.width = ReadIntOr(n["width"], 0, path, where + ".width", 1, kMaxImageSide);
      cam.height = ReadIntOr(n["height"], 0, path, where + ".height", 1, kMaxImageSide);
      if (cam.width < 0 || cam.height < 0) throw Error(path, "'" + where + "' has a negative size");
      if (!n["camera_matrix"].empty()) {
        const cv::FileNode k = n["camera_matrix"];
        if (k.isSeq()) {
          cam.camera_matrix = ReadNumbers(k, 9, path, where + ".camera_matrix");
        } else {
          const cv::Mat K = ReadMatNode(k, path, where + ".camera_matrix");
          if (K.rows != 3 || K.cols != 3) throw Error(path, "'" + where + ".camera_matrix' must be 3x3");
          cv::Mat Kd;
          K.convertTo(Kd, CV_64F);
          cam.camera_matrix.assign(Kd.begin<double>(), Kd.end<double>());
        }
        const auto& m = cam.camera_matrix;
        if (!(m[0] > 0) || !(m[4] > 0) || !std::isfinite(m[2]) || !std::isfinite(m[5]))
          throw Error(path, "'" + where + ".camera_matrix' needs positive, finite focal lengths and a finite principal point");
      }
      spec.cameras[name] = cam;
    }
    if (!spec.cameras.count("left")) throw Error(path, "the rig needs a 'left' camera (the reference frame)");

    const cv::FileNode d = root["depth"];
    if (!d.empty()) {
      if (!d.isMap()) throw Error(path, "'depth' is not a map");
      CheckKeys(d, {"unit_mm", "encoding", "invalid"}, path, "depth.");
      if (!spec.cameras.count("ir")) throw Error(path, "'depth' needs an 'ir' camera in 'cameras'");
      spec.has_depth = true;
      DepthMeasurement& m = spec.depth;
      if (!d["unit_mm"].empty()) m.unit_mm = ReadNumber(d["unit_mm"], path, "depth.unit_mm");
      if (!(m.unit_mm > 0) || !std::isfinite(m.unit_mm)) throw Error(path, "'depth.unit_mm' must be positive");
      const std::string enc = ReadStringOr(d["encoding"], "depth_mm", path, "depth.encoding");
      if (!ParseDepthEncoding(enc, &m.encoding))
        throw Error(path, "'depth.encoding' is '" + enc + "': unknown depth encoding (depth_mm or kinect_disparity)");
      if (!d["invalid"].empty()) {
        const double inv = ReadNumber(d["invalid"], path, "depth.invalid");
        if (inv < 0 || inv > 65535 || inv != std::floor(inv))
          throw Error(path, "'depth.invalid' must be a whole number in 0..65535");
        m.invalid = static_cast<int>(inv);
      }
    }
    const cv::FileNode sp = root["sphere"];
    if (!sp.empty()) {
      if (!sp.isMap()) throw Error(path, "'sphere' is not a map");
      CheckKeys(sp, {"radius_mm"}, path, "sphere.");
      spec.sphere_radius_mm = ReadNumber(sp["radius_mm"], path, "sphere.radius_mm");
      if (!(spec.sphere_radius_mm > 0) || !std::isfinite(spec.sphere_radius_mm))
        throw Error(path, "'sphere.radius_mm' must be positive and finite");
      if (!spec.has_depth) throw Error(path, "'sphere' needs 'depth' (the ball's surface is found in the depth maps)");
    }
    return spec;
  });
}

namespace {

// The image as it is stored, into `decoded` (reused when it has the size and type); false when
// OpenCV cannot read it.
bool Decode(const std::string& path, ImageReadBuffer* b, cv::Mat* decoded) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;  // a folder's "size" is no size to read
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamsize size = in.tellg();
  if (size <= 0) return false;
  b->bytes.resize(static_cast<size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(b->bytes.data()), size)) return false;
  try {
    cv::imdecode(b->bytes, cv::IMREAD_UNCHANGED, decoded);
  } catch (const cv::Exception&) {
    decoded->release();
  }
  return !decoded->empty();
}

}  // namespace

cv::Mat ReadGreyImage(const std::string& path) {
  ImageReadBuffer b;
  cv::Mat grey;
  ReadGreyImage(path, &b, &grey);
  return grey;
}

void ReadGreyImage(const std::string& path, ImageReadBuffer* b, cv::Mat* grey) {
  if (!Decode(path, b, &b->decoded)) throw Error(path, "cannot read image (missing, empty or not an image format OpenCV reads)");
  const cv::Mat& img = b->decoded;
  if (img.channels() == 3) cv::cvtColor(img, *grey, cv::COLOR_BGR2GRAY);
  else if (img.channels() == 4) cv::cvtColor(img, *grey, cv::COLOR_BGRA2GRAY);
  else std::swap(*grey, b->decoded);  // the two buffers take turns: neither is allocated again
  // 16-bit images stay 16-bit: detection brings them to 8 bits its own way (io/detect.h, GreyTo8Bit).
  if (grey->type() != CV_8UC1 && grey->type() != CV_16UC1) throw Error(path, "unsupported image type " + TypeName(*grey));
}

cv::Mat1w ReadDepthMap(const std::string& path) {
  ImageReadBuffer b;
  cv::Mat1w depth;
  ReadDepthMap(path, &b, &depth);
  return depth;
}

void ReadDepthMap(const std::string& path, ImageReadBuffer* b, cv::Mat1w* depth) {
  // PGM by hand: OpenCV takes byte-swapped or 8-bit files without a word (io/pgm.h).
  if (fs::path(path).extension() == ".pgm" || fs::path(path).extension() == ".PGM") {
    *depth = ReadPgm16(path);
    return;
  }
  if (!Decode(path, b, &b->decoded)) throw Error(path, "cannot read depth map (missing, empty or not an image)");
  if (b->decoded.type() != CV_16UC1) throw Error(path, "depth map is " + TypeName(b->decoded) + ", must be 16-bit single channel");
  // A Mat1w that is handed a 16UC1 Mat shares its memory; the swap keeps both buffers for the next frame.
  cv::Mat m = *depth;
  std::swap(m, b->decoded);
  *depth = m;
}

cv::Size Dataset::ImageSize(const std::string& camera) const {
  auto it = spec.cameras.find(camera);
  if (it != spec.cameras.end() && it->second.width > 0) return cv::Size(it->second.width, it->second.height);
  const SensorFrames* s = Sensor(camera);
  if (s && s->width > 0) return cv::Size(s->width, s->height);
  return cv::Size(0, 0);
}

Dataset LoadDataset(const std::string& root, const LoadOptions& options) {
  if (!fs::is_directory(root)) throw Error(root, "not a dataset folder (no such directory)");
  Dataset ds;
  ds.root = root;
  ds.spec = ReadDatasetSpec((fs::path(root) / "dataset.yaml").string());

  std::vector<std::string> sensor_names;
  for (const auto& [name, cam] : ds.spec.cameras) sensor_names.push_back(name);
  if (ds.spec.has_depth) {
    sensor_names.push_back("depth");
    sensor_names.push_back("wall");
  }
  for (const char* folder : {"left", "right", "ir", "depth", "wall"}) {
    if (fs::is_directory(fs::path(root) / folder) &&
        std::find(sensor_names.begin(), sensor_names.end(), folder) == sensor_names.end())
      ds.problems.push_back((fs::path(root) / folder).string() +
                            ": folder ignored, the sensor is not part of the rig in dataset.yaml");
  }

  // Collect candidate files per sensor, then check them (in parallel: decoding is the slow part).
  struct Item {
    std::string sensor, stem, path;
    bool ok = false;
    int width = 0, height = 0;
    std::string type, problem;
  };
  std::vector<Item> items;
  for (const std::string& sensor : sensor_names) {
    const fs::path dir = fs::path(root) / sensor;
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().filename().string()[0] == '.') continue;
      // A symlink loop or a dangling link is that frame's problem, not the whole run's; a FIFO or a
      // device would block the decoder.
      std::error_code ec;
      const bool regular = e.is_regular_file(ec);
      if (ec) {
        ds.problems.push_back(e.path().string() + ": cannot be read (" + ec.message() + "); skipped");
      } else if (!regular) {
        ds.problems.push_back(e.path().string() + (e.is_directory(ec) ? ": a folder, not an image; skipped" : ": not a regular file; skipped"));
      } else {
        files.push_back(e.path());
      }
    }
    std::sort(files.begin(), files.end());
    std::set<std::string> stems;
    for (const auto& f : files) {
      Item it;
      it.sensor = sensor;
      it.stem = f.stem().string();
      it.path = f.string();
      if (!stems.insert(it.stem).second) {
        ds.problems.push_back(it.path + ": a second file for stem '" + it.stem + "'; skipped");
        continue;
      }
      items.push_back(it);
    }
  }
  const bool read = options.read_images;
  ParallelFor(static_cast<int>(items.size()), [&](int i) {
    Item& it = items[i];
    const bool is_depth = it.sensor == "depth" || it.sensor == "wall";
    if (!read) {
      it.ok = true;
      return;
    }
    cv::Mat img;
    try {
      img = cv::imread(it.path, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      img.release();
    }
    if (img.empty()) {
      it.problem = "cannot read image (empty, damaged or not an image format OpenCV reads)";
      return;
    }
    it.width = img.cols;
    it.height = img.rows;
    it.type = TypeName(img);
    if (is_depth && img.type() != CV_16UC1) {
      it.problem = "depth map is " + it.type + ", must be 16-bit single channel";
      return;
    }
    if (!is_depth && img.depth() != CV_8U && img.depth() != CV_16U) {
      it.problem = "image is " + it.type + ", must be 8 or 16 bit";
      return;
    }
    if (is_depth) {
      const DepthMeasurement& m = ds.spec.depth;
      const cv::Mat1w d(img);
      bool any = false;
      for (int v = 0; v < d.rows && !any; ++v)
        for (int u = 0; u < d.cols && !any; ++u) any = m.IsMeasurement(d(v, u));
      if (!any) {
        it.problem = "depth map has no measurement (every value is 0 or the invalid value " + std::to_string(m.invalid) + ")";
        return;
      }
    }
    it.ok = true;
  }, options.threads);

  for (const std::string& sensor : sensor_names) {
    SensorFrames frames;
    // The expected size: dataset.yaml's, else the most common size among the sensor's images. For
    // depth and wall maps the most common size.
    std::map<std::pair<int, int>, int> size_count;
    for (const Item& it : items)
      if (it.sensor == sensor && it.ok && read) size_count[{it.width, it.height}]++;
    std::pair<int, int> expected{0, 0};
    int best = 0;
    for (const auto& [sz, n] : size_count)
      if (n > best) best = n, expected = sz;
    auto cam = ds.spec.cameras.find(sensor);
    if (cam != ds.spec.cameras.end() && cam->second.width > 0) expected = {cam->second.width, cam->second.height};
    for (Item& it : items) {
      if (it.sensor != sensor) continue;
      if (it.ok && read && std::make_pair(it.width, it.height) != expected) {
        it.ok = false;
        it.problem = "image is " + std::to_string(it.width) + "x" + std::to_string(it.height) + " but " +
                     sensor + " images are " + std::to_string(expected.first) + "x" +
                     std::to_string(expected.second);
      }
      if (!it.ok) {
        ds.problems.push_back(it.path + ": " + it.problem + "; frame skipped");
        ++ds.skipped[sensor];
        continue;
      }
      frames.files[it.stem] = it.path;
      frames.type = it.type;
    }
    frames.width = expected.first;
    frames.height = expected.second;
    if (!frames.files.empty()) ds.sensors[sensor] = frames;
  }

  const std::string corners_path = (fs::path(root) / "corners.yaml").string();
  if (fs::exists(corners_path)) {
    ds.has_corners_file = true;
    std::vector<std::string> cams;
    for (const auto& [name, c] : ds.spec.cameras) cams.push_back(name);
    ds.corners = ReadCorners(corners_path, ds.spec.board, cams, &ds.problems);
  }
  if (ds.spec.sphere_radius_mm > 0) {
    const std::string spheres_path = (fs::path(root) / "spheres.yaml").string();
    bool images = false;
    for (const auto& [name, c] : ds.spec.cameras) images = images || ds.Sensor(name) != nullptr;
    if (fs::exists(spheres_path)) {
      std::vector<std::string> cams;
      for (const auto& [name, c] : ds.spec.cameras) cams.push_back(name);
      ds.spheres = ReadSpheres(spheres_path, cams, &ds.problems);
      ds.has_spheres_file = true;
    } else if (!images) {
      throw Error(spheres_path, "dataset.yaml declares a sphere target, but there are neither outlines (spheres.yaml) nor camera images to find the ball in");
    }
  }
  for (const auto& [name, cam] : ds.spec.cameras) {
    if (ds.ImageSize(name).width <= 0)
      throw Error((fs::path(root) / "dataset.yaml").string(),
                  "camera '" + name + "' has " +
                      (ds.skipped.count(name) ? "no usable image (" + std::to_string(ds.skipped.at(name)) + " left out, named above)"
                                              : std::string("no images")) +
                      ", so dataset.yaml must give its width and height");
  }

  std::set<std::string> stems;
  for (const auto& [name, cam] : ds.spec.cameras)
    if (const SensorFrames* s = ds.Sensor(name))
      for (const auto& [stem, path] : s->files) stems.insert(stem);
  if (const SensorFrames* s = ds.Sensor("depth"))
    for (const auto& [stem, path] : s->files) stems.insert(stem);
  for (const auto& o : ds.corners) stems.insert(o.stem);
  ds.board_stems.assign(stems.begin(), stems.end());
  return ds;
}

std::string Dataset::Summary() const {
  std::ostringstream out;
  out << "dataset " << root << "\n";
  out << "  board: " << spec.board.type << " " << spec.board.cols << "x" << spec.board.rows
      << " inner corners, " << spec.board.square_mm << " mm squares\n";
  out << "  board stems: " << board_stems.size() << "\n";
  std::map<std::string, int> corner_count;
  for (const auto& o : corners) corner_count[o.camera]++;
  for (const auto& [name, cam] : spec.cameras) {
    const cv::Size sz = ImageSize(name);
    const SensorFrames* s = Sensor(name);
    out << "  " << name << ": " << CameraModelName(cam.model) << ", " << sz.width << "x" << sz.height << ", "
        << (s ? s->files.size() : 0) << " images";
    if (s) out << " (" << s->type << ")";
    if (has_corners_file) out << ", " << corner_count[name] << " corner observations";
    out << "\n";
  }
  if (spec.has_depth) {
    const SensorFrames* d = Sensor("depth");
    const SensorFrames* w = Sensor("wall");
    out << "  depth: " << DepthEncodingName(spec.depth.encoding);
    if (spec.depth.encoding == DepthEncoding::kDepthMm) out << ", unit " << spec.depth.unit_mm << " mm";
    out << ", invalid value " << spec.depth.invalid << ", " << (d ? d->files.size() : 0) << " board maps";
    if (d) out << " (" << d->width << "x" << d->height << ")";
    out << ", " << (w ? w->files.size() : 0) << " wall maps\n";
  }
  out << "  corners.yaml: " << (has_corners_file ? "yes" : "no") << "\n";
  if (!problems.empty()) {
    out << "  problems (" << problems.size() << "):\n";
    for (const auto& p : problems) out << "    " << p << "\n";
  }
  return out.str();
}

std::vector<std::string> DatasetFiles(const Dataset& ds) {
  namespace fs = std::filesystem;
  std::vector<std::string> files = {(fs::path(ds.root) / "dataset.yaml").string(), (fs::path(ds.root) / "corners.yaml").string(),
                                    (fs::path(ds.root) / "spheres.yaml").string()};
  for (const auto& [sensor, frames] : ds.sensors)
    for (const auto& [stem, path] : frames.files) files.push_back(path);
  return files;
}

}  // namespace rigcal
