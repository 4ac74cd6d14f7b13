#include "io/board_numbering.h"

#include <cmath>
#include <sstream>

#include <opencv2/calib3d.hpp>

namespace rigcal {
namespace {

bool Complete(const CornerObservation& o, const BoardSpec& board) { return static_cast<int>(o.points.size()) == board.NumCorners(); }

std::vector<cv::Point3f> ObjectPoints(const BoardSpec& board) {
  std::vector<cv::Point3f> p;
  for (const auto& c : board.Corners()) p.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()), 0.0f);
  return p;
}

std::vector<cv::Point2f> ImagePoints(const CornerObservation& o) {
  std::vector<cv::Point2f> p;
  for (const auto& q : o.points) p.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  return p;
}

// The board's rotation in a camera (PnP, no distortion); false when PnP fails.
bool BoardRotation(const CornerObservation& o, const BoardSpec& board, const cv::Mat& K, cv::Matx33d* R) {
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(ObjectPoints(board), ImagePoints(o), K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) return false;
  } catch (const cv::Exception&) {
    return false;
  }
  cv::Mat Rm;
  cv::Rodrigues(rvec, Rm);
  *R = cv::Matx33d(Rm);
  return true;
}

double AngleDeg(const cv::Matx33d& A, const cv::Matx33d& B) {
  const cv::Matx33d D = A * B.t();
  const double c = std::clamp((cv::trace(D) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

void Renumber(CornerObservation* o) {
  std::reverse(o->points.begin(), o->points.end());  // (i, j) -> (cols-1-i, rows-1-j): index k -> N-1-k
}

}  // namespace

std::vector<std::string> AgreeBoardNumbering(const BoardSpec& board, const std::map<std::string, cv::Size>& sizes,
                                             std::vector<CornerObservation>* corners) {
  std::vector<std::string> notes;
  if ((board.cols + board.rows) % 2 != 0 || corners->empty()) return notes;
  std::map<std::string, std::vector<CornerObservation*>> by_camera;
  for (auto& o : *corners)
    if (Complete(o, board) && sizes.count(o.camera) && sizes.at(o.camera).area() > 0) by_camera[o.camera].push_back(&o);
  if (by_camera.size() < 2) return notes;
  const std::string ref = by_camera.count("left") ? "left" : by_camera.begin()->first;
  std::map<std::string, cv::Mat> K;
  for (const auto& [cam, obs] : by_camera) {
    std::vector<std::vector<cv::Point3f>> O;
    std::vector<std::vector<cv::Point2f>> I;
    for (const auto* o : obs) O.push_back(ObjectPoints(board)), I.push_back(ImagePoints(*o));
    try {
      K[cam] = cv::initCameraMatrix2D(O, I, sizes.at(cam));
    } catch (const cv::Exception&) {
      const cv::Size s = sizes.at(cam);
      K[cam] = (cv::Mat_<double>(3, 3) << s.width, 0, s.width / 2.0, 0, s.width, s.height / 2.0, 0, 0, 1);
    }
  }
  std::map<std::string, CornerObservation*> ref_by_stem;
  for (auto* o : by_camera.at(ref)) ref_by_stem[o->stem] = o;
  const cv::Matx33d Rz(-1, 0, 0, 0, -1, 0, 0, 0, 1);  // 180 deg about the board's normal
  for (const auto& [cam, obs] : by_camera) {
    if (cam == ref) continue;
    struct Pair {
      CornerObservation* o;
      cv::Matx33d q[2];  // relative rotation with the detection's numbering and turned
    };
    std::vector<Pair> pairs;
    for (auto* o : obs) {
      auto it = ref_by_stem.find(o->stem);
      if (it == ref_by_stem.end()) continue;
      cv::Matx33d Rr, Rc;
      if (!BoardRotation(*it->second, board, K.at(ref), &Rr) || !BoardRotation(*o, board, K.at(cam), &Rc)) continue;
      pairs.push_back({o, {Rr * Rc.t(), Rr * Rz * Rc.t()}});
    }
    if (pairs.empty()) continue;
    // The candidate most frames agree with (ties: the detection's own numbering).
    int best_votes = -1;
    cv::Matx33d best;
    for (int pass = 0; pass < 2; ++pass)
      for (const Pair& a : pairs) {
        int votes = 0;
        for (const Pair& b : pairs) votes += std::min(AngleDeg(a.q[pass], b.q[0]), AngleDeg(a.q[pass], b.q[1])) < 20.0;
        if (votes > best_votes) best_votes = votes, best = a.q[pass];
      }
    int renumbered = 0;
    for (Pair& p : pairs)
      if (AngleDeg(p.q[1], best) < AngleDeg(p.q[0], best)) Renumber(p.o), ++renumbered;
    if (renumbered > 0) {
      std::ostringstream s;
      s << cam << ": the board looks the same turned by 180 degrees; " << renumbered << " of " << pairs.size()
        << " frames shared with " << ref << " renumbered from the other end, so that the two cameras agree (" << best_votes
        << " frames agree on their relative rotation)";
      notes.push_back(s.str());
    }
  }
  return notes;
}

}  // namespace rigcal
