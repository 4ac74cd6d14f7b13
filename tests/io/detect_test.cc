// Chessboard detection against boards drawn here by hand: both detectors find the corners where the
// drawing puts them (OpenCV's pixel-centre convention), in the contract's order (corner 0 at the
// black outer square, index i + j * cols), whichever way the board is turned.
#include "io/detect.h"

#include <cmath>
#include <functional>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace rigcal {
namespace {

constexpr int kSquarePx = 40, kX0 = 160, kY0 = 120;

// Squares (a, b) for a in [-1, cols], b in [-1, rows] on white, (-1, -1) black (docs/conventions.md,
// Board); square (a, b) covers pixel columns kX0 + a s .. kX0 + (a + 1) s - 1, so inner corner (i, j)
// is the boundary between two pixel columns: at x = kX0 + i s - 0.5 in OpenCV's convention (the
// centre of pixel k is at k). Blurred a little, as a lens would.
cv::Mat DrawBoard(const BoardSpec& b, cv::Size size) {
  cv::Mat1b img(size, uchar(230));
  for (int a = -1; a <= b.cols - 1; ++a)
    for (int c = -1; c <= b.rows - 1; ++c)
      if (BoardSpec::SquareIsBlack(a, c))
        img(cv::Rect(kX0 + a * kSquarePx, kY0 + c * kSquarePx, kSquarePx, kSquarePx)).setTo(25);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.2);
  return img;
}

// Every corner where DrawBoard puts it, in the contract's order.
std::vector<Eigen::Vector2d> DrawnCorners(const BoardSpec& b) {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < b.NumCorners(); ++i) pts.emplace_back(kX0 + (i % b.cols) * kSquarePx - 0.5, kY0 + (i / b.cols) * kSquarePx - 0.5);
  return pts;
}

DetectOptions With(Detector detector, bool refine = true) {
  DetectOptions o;
  o.detector = detector;
  o.refine = refine;
  return o;
}

BoardSpec Board(int cols, int rows) {
  BoardSpec b;
  b.cols = cols;
  b.rows = rows;
  b.square_mm = 30;
  return b;
}

double WorstError(const Detection& d, const std::vector<Eigen::Vector2d>& expected) {
  double worst = 0;
  for (size_t i = 0; i < expected.size(); ++i) worst = std::max(worst, (d.points[i] - expected[i]).norm());
  return worst;
}

// Detects the board on `img` turned by `rotate` (cv::rotate's code) and checks every corner against
// `expected` carried through the same turn.
Detection ExpectTurnedCorners(const cv::Mat& img, int rotate, const BoardSpec& b, const DetectOptions& opt,
                              const std::vector<Eigen::Vector2d>& expected,
                              const std::function<Eigen::Vector2d(const Eigen::Vector2d&)>& turn) {
  cv::Mat turned;
  cv::rotate(img, turned, rotate);
  const Detection t = DetectChessboard(turned, b, opt);
  EXPECT_TRUE(t.found) << t.problem;
  if (!t.found) return t;
  std::vector<Eigen::Vector2d> expected_turned;
  for (const auto& p : expected) expected_turned.push_back(turn(p));
  EXPECT_LT(WorstError(t, expected_turned), 0.1) << DetectorName(opt.detector) << ", turned " << rotate;
  return t;
}

class DetectBoth : public ::testing::TestWithParam<Detector> {};

// 9 x 6 inner corners (cols + rows odd: the colours decide the order). Measured worst corner error
// after cornerSubPix: below 1e-6 px for both detectors (the drawing is symmetric about each corner);
// a half-pixel convention error would be 0.7 px.
TEST_P(DetectBoth, CornersWhereTheyAreDrawnInTheContractOrder) {
  const BoardSpec b = Board(9, 6);
  const cv::Size size(640, 480);
  const cv::Mat img = DrawBoard(b, size);
  const DetectOptions opt = With(GetParam());
  const Detection d = DetectChessboard(img, b, opt);
  ASSERT_TRUE(d.found) << d.problem;
  ASSERT_EQ(d.points.size(), 54u);
  EXPECT_FALSE(d.order_ambiguous);
  const std::vector<Eigen::Vector2d> expected = DrawnCorners(b);
  std::cout << DetectorName(GetParam()) << ": worst corner error " << WorstError(d, expected) << " px\n";
  EXPECT_LT(WorstError(d, expected), 0.1) << DetectorName(GetParam());

  // Turned by 180 degrees, pixel (x, y) goes to (w - 1 - x, h - 1 - y); corner 0 is still the one at
  // the black outer square, now at the bottom right.
  ExpectTurnedCorners(img, cv::ROTATE_180, b, opt, expected,
                      [&](const Eigen::Vector2d& p) { return Eigen::Vector2d(size.width - 1 - p.x(), size.height - 1 - p.y()); });
  // Turned by 90 degrees (clockwise: (x, y) -> (h - 1 - y, x)): the same, 6 columns now run down.
  ExpectTurnedCorners(img, cv::ROTATE_90_CLOCKWISE, b, opt, expected,
                      [&](const Eigen::Vector2d& p) { return Eigen::Vector2d(size.height - 1 - p.y(), p.x()); });
}

// 8 x 6 (cols + rows even): the board looks the same turned by 180 degrees. The order is flagged as
// decided by position, with corner 0 the one nearest the image's top left, turned or not.
TEST_P(DetectBoth, SymmetricBoardIsFlaggedAndStartsTopLeft) {
  const BoardSpec b = Board(8, 6);
  const cv::Size size(640, 480);
  const cv::Mat img = DrawBoard(b, size);
  const DetectOptions opt = With(GetParam());
  const std::vector<Eigen::Vector2d> expected = DrawnCorners(b);
  const Detection d = DetectChessboard(img, b, opt);
  ASSERT_TRUE(d.found) << d.problem;
  EXPECT_TRUE(d.order_ambiguous);
  EXPECT_LT(WorstError(d, expected), 0.1);
  // The turned board's top-left corner is the original's last one: expected order reversed and turned.
  const Detection t = ExpectTurnedCorners(img, cv::ROTATE_180, b, opt, {expected.rbegin(), expected.rend()},
                                          [&](const Eigen::Vector2d& p) { return Eigen::Vector2d(size.width - 1 - p.x(), size.height - 1 - p.y()); });
  EXPECT_TRUE(t.order_ambiguous);
  ASSERT_EQ(t.points.size(), expected.size());
  EXPECT_LT(t.points[0].x(), t.points.back().x());
  EXPECT_LT(t.points[0].y(), t.points.back().y());
}

INSTANTIATE_TEST_SUITE_P(Detectors, DetectBoth, ::testing::Values(Detector::kSectorBased, Detector::kClassic),
                         [](const auto& info) { return std::string(DetectorName(info.param)); });

// Without refinement the classic detector's own estimate is used: near the drawing (measured 0.14 px
// worst), and the refined corners are closer (a skipped cornerSubPix must not pass as refined).
TEST(Detect, RefinementMovesCornersOntoTheDrawing) {
  const BoardSpec b = Board(9, 6);
  const cv::Mat img = DrawBoard(b, cv::Size(640, 480));
  const std::vector<Eigen::Vector2d> expected = DrawnCorners(b);
  const Detection r = DetectChessboard(img, b, With(Detector::kClassic, false));
  ASSERT_TRUE(r.found) << r.problem;
  const Detection f = DetectChessboard(img, b, With(Detector::kClassic, true));
  ASSERT_TRUE(f.found);
  std::cout << "classic unrefined " << WorstError(r, expected) << " px, refined " << WorstError(f, expected) << " px\n";
  EXPECT_LT(WorstError(r, expected), 1.5);
  EXPECT_LT(WorstError(f, expected), 0.1);
  EXPECT_LT(WorstError(f, expected), WorstError(r, expected));
}

// No board, an empty image, a board of another size: not found, with the reason.
TEST(Detect, NotFoundSaysWhy) {
  const BoardSpec b = Board(9, 6);
  for (Detector det : {Detector::kSectorBased, Detector::kClassic}) {
    const DetectOptions opt = With(det);
    Detection d = DetectChessboard(cv::Mat1b(480, 640, uchar(128)), b, opt);
    EXPECT_FALSE(d.found);
    EXPECT_EQ(d.problem, "no complete 9x6 board found") << DetectorName(det);
    d = DetectChessboard(cv::Mat(), b, opt);
    EXPECT_FALSE(d.found);
    EXPECT_EQ(d.problem, "empty image");
    d = DetectChessboard(DrawBoard(Board(7, 4), cv::Size(640, 480)), b, opt);
    EXPECT_FALSE(d.found) << DetectorName(det) << ": a 7x4 board taken for 9x6";
  }
  Detector parsed;
  EXPECT_TRUE(ParseDetector("classic", &parsed));
  EXPECT_EQ(parsed, Detector::kClassic);
  EXPECT_TRUE(ParseDetector("sb", &parsed));
  EXPECT_EQ(parsed, Detector::kSectorBased);
  EXPECT_FALSE(ParseDetector("harris", &parsed));
}

// A symmetric board printed the other way round (iai_kinect2's 5x7: the squares at both candidate
// corners 0 are white): the colours decide nothing, and the board is taken anyway, its order by
// position (before: "corners found but their order cannot be matched to the board's colours").
TEST(Detect, SymmetricBoardWithWhiteCornerSquaresIsTaken) {
  const BoardSpec b = Board(5, 7);
  cv::Mat img = DrawBoard(b, cv::Size(640, 560));
  img = 255 - img;  // every square's colour swapped: the outer square at corner 0 is white
  const Detection d = DetectChessboard(img, b, With(Detector::kSectorBased));
  ASSERT_TRUE(d.found) << d.problem;
  EXPECT_TRUE(d.order_ambiguous);
  EXPECT_LT(WorstError(d, DrawnCorners(b)), 0.1);
}

// A dark 16-bit IR image with saturated speckles (a projector-lit or ToF stream, median near 4000):
// divided by 257 as before, the board has 6 grey levels of contrast and its refined corners land up to
// 7 px off (measured 6.96 px worst); stretched from its percentiles it has the full range, the
// detection says so, and the corners are where they are drawn (measured 0.24 px worst: the speckles).
TEST(Detect, DarkSixteenBitImageIsStretched) {
  const BoardSpec b = Board(9, 6);
  const cv::Mat1b drawn = DrawBoard(b, cv::Size(640, 480));
  cv::Mat1w ir(drawn.size());
  for (int v = 0; v < ir.rows; ++v)
    for (int u = 0; u < ir.cols; ++u) ir(v, u) = static_cast<uint16_t>(3000 + 8 * drawn(v, u));  // 3200 .. 4840
  for (int k = 0; k < 300; ++k) ir((k * 7919) % 480, (k * 104729) % 640) = 65535;  // saturated speckles (0.1%)
  std::string note;
  const cv::Mat g = GreyTo8Bit(ir, &note);
  double lo, hi;
  cv::minMaxLoc(g, &lo, &hi);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 255.0);
  EXPECT_NE(note.find("stretched"), std::string::npos) << note;
  const Detection d = DetectChessboard(ir, b, With(Detector::kSectorBased));
  ASSERT_TRUE(d.found) << d.problem;
  EXPECT_NE(d.preprocessing.find("stretched"), std::string::npos);
  EXPECT_LT(WorstError(d, DrawnCorners(b)), 0.3);
  cv::Mat1b divided;
  ir.convertTo(divided, CV_8U, 1.0 / 257);
  const Detection old = DetectChessboard(divided, b, With(Detector::kSectorBased));
  EXPECT_TRUE(!old.found || WorstError(old, DrawnCorners(b)) > 1.0) << "the old way was as good: the image does not test the stretch";
  // A 16-bit image over the whole range is divided by 257, as before, and nothing is said.
  cv::Mat1w full;
  drawn.convertTo(full, CV_16U, 257.0);
  std::string none;
  const cv::Mat g2 = GreyTo8Bit(full, &none);
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(cv::norm(g2, drawn, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace rigcal
