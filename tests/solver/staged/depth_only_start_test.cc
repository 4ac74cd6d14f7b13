// The depth camera of a sensor without IR images from plane correspondences (solver/staged/depth_only_start.h):
// the closed-form transform, the consensus and the misfit ranking against transforms made by hand.
#include "solver/staged/depth_only_start.h"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "residuals/rigid.h"

namespace rigcal {
namespace {

Eigen::Matrix3d Rot(double ax, double ay, double az) { return RotationFromAxisAngle(Eigen::Vector3d(ax, ay, az)); }

// Planes n . p = d in the left frame, moved into the ir frame by p_ir = R p_left + t with the
// equations themselves: n_ir = R n_left, d_ir = d_left + n_ir . t.
TEST(DepthOnly, PlaneCorrespondencesGiveTheTransform) {
  const Eigen::Matrix4d T_ir_left = MakeTransform(Rot(0.01, -0.02, 0.005), Eigen::Vector3d(-25.0, 0.4, 1.1));
  const Eigen::Matrix3d R = T_ir_left.block<3, 3>(0, 0);
  const Eigen::Vector3d t = T_ir_left.block<3, 1>(0, 3);
  std::vector<Plane> left, ir;
  for (const Eigen::Vector3d& n : {Eigen::Vector3d(0.3, 0.1, -1), Eigen::Vector3d(-0.4, 0.2, -1), Eigen::Vector3d(0.1, -0.5, -1),
                                   Eigen::Vector3d(0.0, 0.35, -1), Eigen::Vector3d(0.5, 0.0, -1)}) {
    Plane l;
    l.n = -n.normalized();  // facing the camera: d > 0
    l.d = 900.0 + 300.0 * left.size();
    Plane i;
    i.n = R * l.n;
    i.d = l.d + i.n.dot(t);
    left.push_back(l), ir.push_back(i);
  }
  const Eigen::Matrix4d T = LeftFromIrByPlanes(left, ir);
  EXPECT_LT(RotationDifferenceDeg(T, InverseTransform(T_ir_left)), 1e-9);
  EXPECT_LT((T.block<3, 1>(0, 3) - InverseTransform(T_ir_left).block<3, 1>(0, 3)).norm(), 1e-9);
  // Boards all facing one way leave the translation along the other two directions free: refused.
  std::vector<Plane> same(3, left[0]), same_ir(3, ir[0]);
  try {
    LeftFromIrByPlanes(same, same_ir);
    ADD_FAILURE() << "parallel planes were accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("do not span three directions"), std::string::npos) << e.what();
  }
}

// Eight boards facing the camera at 0.9-2.65 m in the left frame and the same planes in the ir frame
// by the equations (as above).
void EightExactPairs(const Eigen::Matrix4d& T_ir_left, std::vector<Plane>* left, std::vector<Plane>* ir) {
  const std::vector<Eigen::Vector3d> normals = {{0.3, 0.1, -1}, {-0.4, 0.2, -1}, {0.1, -0.5, -1}, {0.7, 0.0, -1},
                                                {0.0, 0.35, -1}, {0.5, 0.0, -1}, {-0.2, -0.3, -1}, {0.2, 0.6, -1}};
  for (size_t k = 0; k < normals.size(); ++k) {
    Plane l;
    l.n = -normals[k].normalized();
    l.d = 900.0 + 250.0 * k;
    Plane i;
    i.n = T_ir_left.block<3, 3>(0, 0) * l.n;
    i.d = l.d + i.n.dot(T_ir_left.block<3, 1>(0, 3));
    left->push_back(l), ir->push_back(i);
  }
}

// Six true pairs and two planes fitted across board and background (normals 40 and 70 deg off,
// distances 1.5 m short): the consensus keeps exactly the six, and their transform is exact.
TEST(DepthOnly, PlanesNoTransformExplainsAreLeftOut) {
  const Eigen::Matrix4d T_ir_left = MakeTransform(Rot(0.004, 0.006, -0.002), Eigen::Vector3d(-25.0, 0.4, 1.1));
  std::vector<Plane> left, ir;
  EightExactPairs(T_ir_left, &left, &ir);
  for (int k : {3, 7}) {  // a mixed fit: tilted away by 40 / 70 deg about x, much nearer
    ir[k].n = Rot(k == 3 ? 0.70 : 1.22, 0, 0) * ir[k].n;
    ir[k].d = left[k].d - 1500.0;
  }
  const std::vector<int> keep = ConsistentPlanes(left, ir, 6.0, 60.0);
  EXPECT_EQ(keep, (std::vector<int>{0, 1, 2, 4, 5, 6}));
  std::vector<Plane> kl, ki;
  for (int k : keep) kl.push_back(left[k]), ki.push_back(ir[k]);
  const Eigen::Matrix4d T = LeftFromIrByPlanes(kl, ki);
  EXPECT_LT(RotationDifferenceDeg(T, InverseTransform(T_ir_left)), 1e-9);
  EXPECT_LT((T.block<3, 1>(0, 3) - InverseTransform(T_ir_left).block<3, 1>(0, 3)).norm(), 1e-9);
  // With all eight the least-squares transform is centimetres off: the consensus is what saves it.
  EXPECT_GT((LeftFromIrByPlanes(left, ir).block<3, 1>(0, 3) - InverseTransform(T_ir_left).block<3, 1>(0, 3)).norm(), 20.0);
  // Fewer than four pairs: nothing to vote with, all kept.
  EXPECT_EQ(ConsistentPlanes({left[0], left[1], left[3]}, {ir[0], ir[1], ir[3]}, 6.0, 60.0), (std::vector<int>{0, 1, 2}));
}

// Four exact pairs and four moved by hand: 12 mm along the normal (1.2 of the 10 mm unit), 25 mm
// (2.5), 0.5 deg (0.5 of the 1 deg unit; its distance moves by under 0.1 mm) and 4 mm (0.4). Worst first:
// 25 mm, 12 mm, 0.5 deg, 4 mm, then the exact ones.
TEST(DepthOnly, PlanesRankedByTheirMisfitWorstFirst) {
  const Eigen::Matrix4d T_ir_left = MakeTransform(Rot(0.004, 0.006, -0.002), Eigen::Vector3d(-25.0, 0.4, 1.1));
  const std::vector<std::string> stems = {"a", "b", "c", "d", "e", "f", "g", "h"};
  std::vector<Plane> left, ir;
  EightExactPairs(T_ir_left, &left, &ir);
  ir[1].d += 12.0;
  ir[4].d -= 25.0;
  ir[6].n = Rot(0.5 * M_PI / 180, 0, 0) * ir[6].n;
  ir[7].d += 4.0;
  const std::vector<std::string> order = RankByPlaneMisfit(left, ir, stems, InverseTransform(T_ir_left));
  ASSERT_EQ(order.size(), 8u);
  EXPECT_EQ(std::vector<std::string>(order.begin(), order.begin() + 4), (std::vector<std::string>{"e", "b", "g", "h"}));
  // The exact pairs' misfits are rounding (1e-13): any order among them.
  std::vector<std::string> rest(order.begin() + 4, order.end());
  std::sort(rest.begin(), rest.end());
  EXPECT_EQ(rest, (std::vector<std::string>{"a", "c", "d", "f"}));
}

}  // namespace
}  // namespace rigcal
