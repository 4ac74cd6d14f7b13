#include "io/detect.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "io/corners_file.h"
#include "io/error.h"
#include "io/parallel.h"

namespace rigcal {

bool ParseDetector(const std::string& name, Detector* d) {
  if (name == "sb") *d = Detector::kSectorBased;
  else if (name == "classic") *d = Detector::kClassic;
  else return false;
  return true;
}

const char* DetectorName(Detector d) { return d == Detector::kSectorBased ? "sb" : "classic"; }

namespace {

// Mean grey level in a small disc around p (radius r px); NaN if outside the image.
double MeanAround(const cv::Mat& grey, const Eigen::Vector2d& p, double r) {
  const int x0 = static_cast<int>(std::floor(p.x() - r)), x1 = static_cast<int>(std::ceil(p.x() + r));
  const int y0 = static_cast<int>(std::floor(p.y() - r)), y1 = static_cast<int>(std::ceil(p.y() + r));
  if (x0 < 0 || y0 < 0 || x1 >= grey.cols || y1 >= grey.rows) return NAN;
  double sum = 0;
  int n = 0;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      if ((x - p.x()) * (x - p.x()) + (y - p.y()) * (y - p.y()) <= r * r) sum += grey.at<uchar>(y, x), ++n;
  return n > 0 ? sum / n : NAN;
}

}  // namespace

bool NormalizeCornerOrder(const cv::Mat& grey, const BoardSpec& board, std::vector<Eigen::Vector2d>* points,
                          bool* ambiguous) {
  const int C = board.cols, R = board.rows;
  const std::vector<Eigen::Vector2d> in = *points;
  // Candidate maps from board index (i, j) to the detector's list index. The detector lists rows of
  // C points (or, for square boards, possibly columns).
  struct Candidate {
    std::vector<Eigen::Vector2d> pts;
    double score_top_left;
  };
  std::vector<Candidate> good;
  const int symmetries = C == R ? 8 : 4;
  for (int s = 0; s < symmetries; ++s) {
    std::vector<Eigen::Vector2d> pts(C * R);
    for (int j = 0; j < R; ++j) {
      for (int i = 0; i < C; ++i) {
        int a = (s & 1) ? C - 1 - i : i;
        int b = (s & 2) ? R - 1 - j : j;
        if (s & 4) std::swap(a, b);  // transposed (square boards only)
        pts[i + j * C] = in[a + b * C];
      }
    }
    auto P = [&](int i, int j) { return pts[i + j * C]; };
    const Eigen::Vector2d dx = P(1, 0) - P(0, 0), dy = P(0, 1) - P(0, 0);
    if (dx.x() * dy.y() - dx.y() * dy.x() <= 0) continue;  // left-handed: board seen from behind
    // Square (0, 0) is black, square (1, 0) white (CONTRACT.md: (a + b) even is black).
    const double r = 0.2 * std::min(dx.norm(), dy.norm());
    const double black = MeanAround(grey, 0.5 * (P(0, 0) + P(1, 1)), r);
    const double white = MeanAround(grey, 0.5 * (P(1, 0) + P(2, 1)), r);
    // A board that looks the same turned by 180 degrees (cols + rows even) has the same colour at both
    // candidate corners 0; printed with that square white (iai_kinect2's 5x7), the colours decide
    // nothing either way: both orderings stay, and the cameras of a frame are brought to agree by
    // geometry (io/board_numbering.h).
    if (!(black < white) && (C + R) % 2 != 0) continue;
    good.push_back({pts, P(0, 0).x() + P(0, 0).y()});
  }
  if (good.empty()) return false;
  std::sort(good.begin(), good.end(), [](const Candidate& a, const Candidate& b) { return a.score_top_left < b.score_top_left; });
  *ambiguous = good.size() > 1;
  *points = good.front().pts;
  return true;
}

cv::Mat GreyTo8Bit(const cv::Mat& in, std::string* note) {
  cv::Mat grey = in;
  if (grey.channels() != 1) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
  if (grey.depth() == CV_8U) return grey;
  if (grey.depth() != CV_16U) {
    grey.convertTo(grey, CV_8U);
    return grey;
  }
  // Percentiles from a histogram of the 16-bit values.
  std::vector<int> hist(65536, 0);
  for (int v = 0; v < grey.rows; ++v) {
    const uint16_t* row = grey.ptr<uint16_t>(v);
    for (int u = 0; u < grey.cols; ++u) ++hist[row[u]];
  }
  const double total = static_cast<double>(grey.total());
  int lo = 0, hi = 65535;
  double seen = 0;
  for (int k = 0; k < 65536; ++k) {
    seen += hist[k];
    if (seen < 0.005 * total) lo = k + 1;
    if (seen >= 0.995 * total) {
      hi = k;
      break;
    }
  }
  cv::Mat out;
  if (hi - lo >= 16384 || hi <= lo) {
    grey.convertTo(out, CV_8U, 1.0 / 257);
    return out;
  }
  grey.convertTo(out, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
  if (note) *note = "16-bit values " + std::to_string(lo) + "-" + std::to_string(hi) + " (0.5th-99.5th percentile) stretched to 8 bits";
  return out;
}

namespace {

// The detector on one 8-bit image: corners in OpenCV's order, refined, or a reason.
bool FindCorners(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& options, std::vector<cv::Point2f>* out,
                 std::string* problem);

}  // namespace

Detection DetectChessboard(const cv::Mat& grey_in, const BoardSpec& board, const DetectOptions& options) {
  Detection d;
  if (grey_in.empty()) {
    d.problem = "empty image";
    return d;
  }
  cv::Mat grey = GreyTo8Bit(grey_in, &d.preprocessing);
  std::vector<cv::Point2f> corners;
  if (!FindCorners(grey, board, options, &corners, &d.problem)) return d;
  for (const auto& c : corners) d.points.emplace_back(c.x, c.y);
  if (!NormalizeCornerOrder(grey, board, &d.points, &d.order_ambiguous)) {
    d.points.clear();
    d.problem = "corners found but their order cannot be matched to the board's colours";
    return d;
  }
  d.found = true;
  return d;
}

namespace {

bool FindCorners(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& options, std::vector<cv::Point2f>* out,
                 std::string* problem) {
  const cv::Size pattern(board.cols, board.rows);
  std::vector<cv::Point2f> corners;
  bool found = false;
  try {
    if (options.detector == Detector::kSectorBased) {
      const int flags = cv::CALIB_CB_NORMALIZE_IMAGE;
      found = cv::findChessboardCornersSB(grey, pattern, corners, flags);
      if (!found) found = cv::findChessboardCornersSB(grey, pattern, corners, flags | cv::CALIB_CB_EXHAUSTIVE);
    } else {
      found = cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    }
    if (found && options.refine && static_cast<int>(corners.size()) == board.NumCorners()) {
      // The window follows the board's size in the image: a third of the smallest corner spacing,
      // at most 7 (a 15x15 window); larger windows reach the neighbouring corners on small boards.
      double spacing = 1e9;
      for (int j = 0; j < board.rows; ++j)
        for (int i = 0; i + 1 < board.cols; ++i)
          spacing = std::min<double>(spacing, cv::norm(corners[i + 1 + j * board.cols] - corners[i + j * board.cols]));
      const int win = std::max(2, std::min(7, static_cast<int>(std::lround(spacing / 3))));
      cv::cornerSubPix(grey, corners, cv::Size(win, win), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    }
  } catch (const cv::Exception& e) {
    *problem = std::string("OpenCV detector failed: ") + e.what();
    return false;
  }
  if (!found || static_cast<int>(corners.size()) != board.NumCorners()) {
    *problem = "no complete " + std::to_string(board.cols) + "x" + std::to_string(board.rows) + " board found";
    return false;
  }
  *out = corners;
  return true;
}

}  // namespace

std::vector<std::string> DetectionNotes(const std::vector<std::string>& cameras, const std::vector<Detection>& detections) {
  std::map<std::string, std::map<std::string, int>> done_to;  // camera -> what was done -> images
  std::map<std::string, int> per_camera;
  for (size_t i = 0; i < detections.size(); ++i) {
    ++per_camera[cameras[i]];
    if (detections[i].preprocessing.find("stretched") != std::string::npos)
      ++done_to[cameras[i]]["16-bit values stretched from their 0.5th-99.5th percentile to 8 bits"];
  }
  std::vector<std::string> notes;
  for (const auto& [cam, what] : done_to)
    for (const auto& [text, n] : what) notes.push_back(cam + ": " + std::to_string(n) + " of " + std::to_string(per_camera[cam]) + " images: " + text);
  return notes;
}

DatasetDetection DetectDataset(const Dataset& ds, const DetectOptions& options, int threads,
                               const std::function<void(int, int)>& progress) {
  struct Job {
    std::string camera, stem, path;
  };
  std::vector<Job> jobs;
  for (const auto& [name, cam] : ds.spec.cameras)
    if (const SensorFrames* s = ds.Sensor(name))
      for (const auto& [stem, path] : s->files) jobs.push_back({name, stem, path});
  std::vector<Detection> results(jobs.size());
  std::vector<char> unreadable(jobs.size(), 0);
  std::atomic<int> done{0};
  ParallelFor(static_cast<int>(jobs.size()), [&](int i) {
    cv::Mat image;
    try {
      image = ReadGreyImage(jobs[i].path);
    } catch (const Error& e) {
      results[i].problem = e.what();
      unreadable[i] = 1;
    }
    try {
      if (!unreadable[i]) results[i] = DetectChessboard(image, ds.spec.board, options);
    } catch (const Error& e) {
      results[i].problem = e.what();
    }
    const int n = ++done;
    if (progress) progress(n, static_cast<int>(jobs.size()));
  }, threads);
  DatasetDetection out;
  out.images = static_cast<int>(jobs.size());
  std::vector<std::string> cameras;
  for (const auto& j : jobs) cameras.push_back(j.camera);
  out.notes = DetectionNotes(cameras, results);
  for (size_t i = 0; i < jobs.size(); ++i) {
    ++out.images_of[jobs[i].camera];
    out.unreadable_of[jobs[i].camera] += unreadable[i];
    if (!results[i].found) {
      out.problems.push_back(jobs[i].path + ": " + results[i].problem + "; left out of the corner steps");
      continue;
    }
    CornerObservation o{jobs[i].camera, jobs[i].stem, {}, results[i].points};
    for (int k = 0; k < ds.spec.board.NumCorners(); ++k) o.ids.push_back(k);
    out.ambiguous += results[i].order_ambiguous;
    out.corners.push_back(std::move(o));
  }
  return out;
}

void KeepCornersOfUnreadableCameras(const std::string& cache_path, const Dataset& ds, DatasetDetection* det) {
  std::vector<std::string> lost;
  // Unreadable at loading (LoadDataset leaves the file out) or at detection.
  for (const auto& [name, cam] : ds.spec.cameras) {
    const int tried = det->images_of[name] + (ds.skipped.count(name) ? ds.skipped.at(name) : 0);
    if (tried > 0 && det->unreadable_of[name] == det->images_of[name]) lost.push_back(name);
  }
  if (lost.empty() || !std::filesystem::exists(cache_path)) return;
  std::vector<std::string> cameras, problems;
  for (const auto& [name, cam] : ds.spec.cameras) cameras.push_back(name);
  std::vector<CornerObservation> cached;
  try {
    cached = ReadCorners(cache_path, ds.spec.board, cameras, &problems);
  } catch (const Error&) {
    return;  // an unreadable cache has nothing to keep
  }
  for (const std::string& cam : lost) {
    int kept = 0;
    for (const auto& o : cached)
      if (o.camera == cam) det->corners.push_back(o), ++kept;
    if (kept > 0)
      det->notes.push_back(cam + ": none of its " + std::to_string(det->images_of[cam] + (ds.skipped.count(cam) ? ds.skipped.at(cam) : 0)) +
                           " images could be read; its " +
                           std::to_string(kept) + " boards from " + cache_path + " are kept");
  }
}

}  // namespace rigcal
