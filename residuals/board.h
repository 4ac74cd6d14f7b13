// The calibration board's geometry in the board frame (CONTRACT.md): origin at the first inner
// corner, x along the corner columns, y along the rows, z = 0; corner (i, j) is (i s, j s, 0) and
// has index i + j * cols. The square touching corner 0 from outside (x, y in [-s, 0]) is black.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace rigcal {

struct BoardSpec {
  std::string type = "chessboard";
  int cols = 0;  // inner corners along x
  int rows = 0;  // inner corners along y
  double square_mm = 0.0;
  // White margin around the outer squares, in mm (the simulator draws it; detection ignores it).
  double margin_mm = 0.0;

  int NumCorners() const { return cols * rows; }
  Eigen::Vector3d Corner(int index) const {
    return Eigen::Vector3d((index % cols) * square_mm, (index / cols) * square_mm, 0.0);
  }
  std::vector<Eigen::Vector3d> Corners() const {
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < NumCorners(); ++i) pts.push_back(Corner(i));
    return pts;
  }
  // Is the square whose lower corner is (a s, b s) black? Square (-1, -1) is black.
  static bool SquareIsBlack(int a, int b) { return ((a + b) % 2 + 2) % 2 == 0; }
  // The board's printed outline (squares, without margin): x in [-s, cols s], y in [-s, rows s].
  double MinX() const { return -square_mm; }
  double MaxX() const { return cols * square_mm; }
  double MinY() const { return -square_mm; }
  double MaxY() const { return rows * square_mm; }
  std::string Validate() const;
};

}  // namespace rigcal
