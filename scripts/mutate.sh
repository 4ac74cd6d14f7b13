#!/usr/bin/env bash
# Mutation check (issue 18): applies small wrong changes to the core, one at a time, to a copy of the
# tree, builds it, runs the suite (stopping at the first failure) and prints which mutations survived.
# Slow (a build and up to a whole suite per mutation): not run in CI.
#   scripts/mutate.sh            every mutation below
#   scripts/mutate.sh 3 7        only mutations 3 and 7 (1-based)
# Each mutation: file | sed expression | what it breaks. The sed expression must change the file.
set -euo pipefail
cd "$(dirname "$0")/.."
MUTATIONS=(
  "solver/evaluate/compare.cc|s/e.translation_mm = (truth.topRightCorner<3, 1>() - est.topRightCorner<3, 1>()).norm();/e.translation_mm = 0.5 * (truth.topRightCorner<3, 1>() - est.topRightCorner<3, 1>()).norm();/|compare halves the translation error"
  "residuals/rigid.cc|s/const double yaw = std::atan2(R(1, 0), R(0, 0));/const double yaw = std::atan2(R(2, 1), R(2, 2));/|yaw reported as roll"
  "residuals/depth_model.h|s/const T pixel\[2\] = {u + shift_uv\[0\], v + shift_uv\[1\]};/const T pixel[2] = {u - shift_uv[0], v + shift_uv[1]};/|depth shift applied in the wrong direction"
  "solver/joint/joint_noise.cc|s/1.4826 \* v\[v.size() \/ 2\]/v[v.size() \/ 2]/|noise estimate without the MAD factor"
  "solver/joint/frame_rejection.cc|s/constexpr double kOutlierSigmas = 5.0;/constexpr double kOutlierSigmas = 0.5;/|frame rejection's outlier share at 0.5 sigma"
  "io/export_ros.cc|s/P2.at<double>(0, 3) \*= 1e-3/P2.at<double>(0, 3) *= 1.0/|ROS baseline in mm"
  "io/export_kalibr.cc|s/T(r, 3) \* 1e-3/T(r, 3)/|Kalibr translation in mm"
  "solver/start/fast_start.cc|s/for (double k : {0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0})/for (double k : {1.0})/|fast start without its focal scan"
  "io/corners_file.cc|s/if (!seen_views.insert({o.camera, o.stem}).second) {/if (false) {/|duplicate views accepted"
  "solver/calibrate.cc|s/p->Count(ResidualKind::kWallDepth) == 0 \&\& !r->o.estimate_d_without_walls/false/|D free without walls"
  "residuals/depth_model_herrera.h|s/const T dk = m + Spatial(g, s, d, m);/const T dk = m - Spatial(g, s, d, m);/|herrera correction with the pattern's sign flipped"
  "residuals/depth_model_linear.h|s/\*z = s\[0\] \* raw_mm + s\[1\];/*z = s[0] * raw_mm - s[1];/|linear model subtracting eta"
  "solver/staged/depth_only_start.cc|s/Eigen::Matrix3d R = svd.matrixV() \* svd.matrixU().transpose();/Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();/|plane-correspondence rotation transposed"
  "io/yaml_util.cc|s/if (add(\&block.back(), key)) return path(block.back().name, key);/if (false) return \"\";/|duplicate block keys accepted"
  "io/calibration_input.cc|s/  if (lo == hi)/  if (false)/|constant depth maps accepted"
  "solver/joint/frame_rejection.cc|s/const double front_sign = dm_dz > 0 ? -1.0 : 1.0;/const double front_sign = dm_dz > 0 ? 1.0 : -1.0;/|'in front of the board' read the wrong way"
  "io/yaml_util.cc|s/!(v >= lo \\&\\& v <= hi)/false/|sizes and counts without their ranges"
  "io/calibration_input.cc|s/if ((hi - lo).norm() < 2.0)/if ((hi - lo).norm() < 0.0)/|corners all at one point accepted"
  "io/import_kalibr.cc|s/T.block<3, 1>(0, 3) \*= 1e3;/T.block<3, 1>(0, 3) *= 1.0;/|Kalibr import keeps metres"
  "io/import_ros.cc|s/const Eigen::Vector3d t(right.P(0, 3) \/ fx,/const Eigen::Vector3d t(-right.P(0, 3) \/ fx,/|ROS import with the baseline's sign flipped"
  "io/import_opencv.cc|s/calib.T_left_right = InverseTransform(T_right_left);/calib.T_left_right = T_right_left;/|OpenCV import's R, T taken the wrong way round"
  "solver/evaluate/check.cc|s/calib.CameraFromLeft(to) \* InverseTransform(calib.CameraFromLeft(from))/calib.CameraFromLeft(from) * InverseTransform(calib.CameraFromLeft(to))/|check carries corners by the inverse transform"
  "solver/evaluate/check.cc|s/t.predicted_px = std::sqrt(2 \* sigma_to \* sigma_to/t.predicted_px = std::sqrt(sigma_to * sigma_to/|check's prediction per corner, not per 2D point"
  "solver/evaluate/check.cc|s/return TrimmedStandardDeviation(\&diffs) \/ std::sqrt(2.0);/return TrimmedStandardDeviation(\&diffs);/|check's depth noise of the differences, not of the residuals"
  "solver/start/initial_start.cc|s/if (c.camera != \"left\") continue;/if (c.camera != \"right\") continue;/|initial start's board poses from the right camera's corners"
  "residuals/camera_models.h|s/t2 \* (params\[5\] + t2 \* (params\[6\]/t2 * (params[6] + t2 * (params[5]/|fisheye k2 and k3 swapped"
  "residuals/camera_models.h|s/p2 \* (r2 + T(2) \* x \* x)/p2 * (r2 + T(2) * y * y)/|pinhole tangential term with y for x"
  "io/detect.cc|s/if (found \&\& options.refine \&\& /if (false \&\& options.refine \&\& /|cornerSubPix skipped"
  "residuals/geometry.cc|s/if (d < 0) normal = -normal, d = -d;/(void)0;/|plane normal not oriented away from the origin"
  "solver/apply/apply.cc|s/if (!fill_holes /if (true /|registration never fills holes"
  "solver/staged/depth_only_start.cc|s/!FitPlaneAlongRays(/!FitPlane(/g|the depth-only start's board planes by total least squares"
  "solver/staged/depth_only_start.cc|s/return a.first > b.first;/return a.first < b.first;/|the start's plane misfit ranked best first"
  "solver/calibrate.cc|s/constexpr double kHeldBackShare = 0.3;/constexpr double kHeldBackShare = 0.0;/|none of the depth-only start's worst frames held back"
  "residuals/geometry.cc|s/plane->d = 1.0 \/ norm;/plane->d = 0.5 \/ norm;/|FitPlaneAlongRays' distance halved"
  "solver/evaluate/scene_check.cc|s/    shift -= eg \/ gg;/    shift += eg \/ gg;/|scene check's photometric step the wrong way"
  "solver/evaluate/scene_check.cc|s/TwoSidedNormalQuantile(o_.family_alarm \/ std::max(1, judged))/TwoSidedNormalQuantile(o_.family_alarm)/|scene check's limit without the family's correction"
  "solver/joint/joint_blocks.cc|s/  D \*= 1.0 \/ k;//;s/  d.distortion_map = D;/  d.distortion_map = D * (1.0 \/ k);/|the result written into the start's D (aliasing)"
  "solver/joint/joint_detail.cc|s/constexpr double kMaxShrink = 0.5;/constexpr double kMaxShrink = 1.0;/|a per-pixel detail kept when it is noise"
  "io/rectification.cc|s/fs << \"R1\" << rect.R1 << \"R2\" << rect.R2/fs << \"R1\" << rect.R2 << \"R2\" << rect.R1/|rectification file with R1 and R2 swapped"
  "solver/staged/staged.cc|s/if (min_views < 3)/if (min_views < 2)/|staged options accept 2 views"
  "solver/staged/depth_only_start.cc|s/if (keep.size() < pl.size()) {/if (false) {/|depth-only start keeps planes no transform explains"
  "residuals/depth_model_polynomial.h|s/if (!(disc > T(1e4))) return false;/if (!(disc > T(0))) return false;/|polynomial inverse accepts a correction that folds over"
  "solver/apply/apply.cc|s/  return r > b ? r - 1.0f : r;/  return r - 1.0f;/|registration marks blocks with a floor one too low (skips most blocks with a pixel centre)"
  "solver/apply/apply.cc|s/const float wa_px = q.w00 + la1 \* q.wa + la2 \* q.wd/const float wa_px = q.w00 + la2 * q.wa + la1 * q.wd/|registration's 1/Z in a triangle with two barycentric weights swapped"
  "solver/apply/apply.cc|s/static_cast<int>(py \* width + px)/static_cast<int>(py * width + px + 1)/|registration's single-pixel path one column off"
  "solver/evaluate/check.cc|s/const bool model_moved = k.calib.depth->params != calib.depth->params;/const bool model_moved = false;/|check's sigma directions without the depth model's re-correction"
  "solver/joint/model_check.cc|s/return mean \* mean - pool.sum_sigma2 \/ pool.sigmas \/ pool.n;/return mean * mean;/|model check's structure size with the noise's share left in"
  "solver/calibrate.cc|s/CopyCameraValues(\*r->depth_stage, \&r->b);/(void)0;/|the guard's fall-back without the corners' cameras"
  "solver/uncertainty/marginal_covariance.cc|s/else J.middleCols(col, l.size\[b\]).noalias() = amb\[b\] \* it->second;/else J.middleCols(col, l.size[b]) = amb[b].leftCols(l.size[b]);/|covariance without the manifolds' Plus Jacobian"
)
only=("$@")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git ls-files -z | xargs -0 cp --parents -t "$work"
echo "mutate: building the unmutated copy in $work"
(cd "$work" && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null && cmake --build build -j"$(nproc)" >/dev/null)
survivors=0
for i in "${!MUTATIONS[@]}"; do
  n=$((i + 1))
  if [ ${#only[@]} -gt 0 ] && ! printf '%s\n' "${only[@]}" | grep -qx "$n"; then continue; fi
  IFS='|' read -r file expr what <<<"${MUTATIONS[$i]}"
  cp "$work/$file" "$work/$file.orig"
  sed -i "$expr" "$work/$file"
  if cmp -s "$work/$file" "$work/$file.orig"; then
    echo "mutation $n ($what): the expression no longer matches $file; fix the list"
    mv "$work/$file.orig" "$work/$file"
    survivors=$((survivors + 1))
    continue
  fi
  if ! (cd "$work" && cmake --build build -j"$(nproc)" >/dev/null 2>&1); then
    echo "mutation $n ($what): does not build (not a useful mutation)"
  elif (cd "$work/build" && ctest -j"$(nproc)" --stop-on-failure --timeout 900 >/dev/null 2>&1); then
    echo "mutation $n ($what): SURVIVED"
    survivors=$((survivors + 1))
  else
    echo "mutation $n ($what): caught"
  fi
  mv "$work/$file.orig" "$work/$file"
done
echo "mutate: $survivors survivor(s)"
[ "$survivors" -eq 0 ]
