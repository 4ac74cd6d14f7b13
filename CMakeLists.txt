cmake_minimum_required(VERSION 3.16)
project(rigcal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Checked builds (scripts/sanitize.sh, docs/robustness.md): every target of the tree instrumented.
option(RIGCAL_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RIGCAL_FUZZ "also build libFuzzer harnesses of the file readers (clang only)" OFF)
if(RIGCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RIGCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RIGCAL_FUZZ needs clang (CXX=clang++): libFuzzer is clang's")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Ceres 2.1 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d OPTIONAL_COMPONENTS rgbd)
find_package(glog REQUIRED)
find_package(gflags REQUIRED)
# yaml-cpp reads Kalibr's and ROS's YAML (block sequences OpenCV's FileStorage refuses): rigcal import.
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

# Warnings are for our own code; third-party headers come in as SYSTEM includes.
set(RIGCAL_WARNINGS -Wall -Wextra -Wno-unused-parameter)

add_library(rigcal_core
  residuals/camera.cc
  residuals/rigid.cc
  residuals/geometry.cc
  residuals/depth_model.cc
  residuals/depth_residual.cc
  residuals/sphere.cc
  residuals/sphere_depth_residual.cc
  io/atomic_file.cc
  io/calibration_file.cc
  io/corners_file.cc
  io/spheres_file.cc
  io/point_list.cc
  io/dataset.cc
  io/depth_rays.cc
  io/rectification.cc
  io/export_format.cc
  io/export_opencv.cc
  io/export_ros.cc
  io/export_kalibr.cc
  io/export_json.cc
  io/export_orbslam3.cc
  io/import_format.cc
  io/import_opencv.cc
  io/import_ros.cc
  io/import_kalibr.cc
  io/import_herrera.cc
  io/import_iai_kinect2.cc
  io/pgm.cc
  io/board_numbering.cc
  io/capture_format.cc
  io/capture_herrera.cc
  io/capture_iai_kinect2.cc
  io/distortion_refit.cc
  io/detect.cc
  io/calibration_input.cc
  io/parallel.cc
  io/ordered_stream.cc
  io/yaml_util.cc
  solver/evaluate/compare.cc
  solver/evaluate/check.cc
  solver/evaluate/scene_check.cc
  solver/evaluate/registration_sigmas.cc
  solver/apply/apply.cc
  solver/apply/fuse.cc
  solver/sphere/sphere_features.cc
  solver/sphere/disparity_start.cc
  solver/sphere/dcct.cc
  solver/sphere/sphere_refine.cc
  solver/sphere/radius_check.cc
  solver/staged/rig_geometry.cc
  solver/staged/staged.cc
  solver/start/fast_start.cc
  solver/start/initial_start.cc
  solver/staged/staged_depth.cc
  solver/joint/joint_options.cc
  solver/joint/joint_blocks.cc
  solver/staged/depth_only_start.cc
  solver/joint/depth_samples.cc
  solver/joint/depth_geometry_cache.cc
  solver/joint/joint_problem.cc
  solver/joint/frame_rejection.cc
  solver/joint/joint_residuals.cc
  solver/joint/joint_noise.cc
  solver/joint/joint_detail.cc
  solver/uncertainty/marginal_covariance.cc
  solver/joint/model_check.cc
  solver/uncertainty/projection_uncertainty.cc
  solver/uncertainty/parameter_requests.cc
  solver/uncertainty/camera_guard.cc
  solver/uncertainty/consider.cc
  solver/calibrate.cc
  solver/calibrate_report.cc
  solver/calibrate_html.cc
  io/scenario.cc
  io/simulate.cc
  io/simulate_sphere.cc
  io/simulate_scene.cc
  io/detect_sphere.cc
  io/study_spec.cc
  io/csv.cc
  io/plot.cc
  io/progress.cc
  io/markdown_html.cc
  io/html_page.cc
  solver/evaluate/study.cc
)
target_include_directories(rigcal_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(rigcal_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rigcal_core PUBLIC Ceres::ceres Eigen3::Eigen ${OpenCV_LIBS} glog::glog yaml-cpp Threads::Threads)
target_compile_options(rigcal_core PRIVATE ${RIGCAL_WARNINGS})
# The heavy headers almost every file reads, parsed once (README: the first run's build time).
option(RIGCAL_PCH "precompile the common headers" ON)
if(RIGCAL_PCH)
  target_precompile_headers(rigcal_core PRIVATE <algorithm> <cmath> <filesystem> <map> <sstream> <string> <vector>
                            <glog/logging.h> <Eigen/Core> <Eigen/Dense> <opencv2/core.hpp> <ceres/ceres.h>)
endif()
# Registration's per-pixel loops (solver/apply/apply.cc) vectorise only when the compiler may assume that
# floating-point operations do not trap (GCC 12, -fopt-info-vec: "control flow in loop" otherwise);
# rigcal never reads the floating-point exception flags.
set_source_files_properties(solver/apply/apply.cc PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

add_executable(rigcal
  tools/main.cc
  tools/command.cc
  tools/log_routing.cc
  tools/cmd_info.cc
  tools/cmd_show.cc
  tools/cmd_export.cc
  tools/cmd_import.cc
  tools/cmd_convert.cc
  tools/cmd_check.cc
  tools/cmd_simulate.cc
  tools/cmd_detect.cc
  tools/cmd_staged.cc
  tools/cmd_compare.cc
  tools/cmd_calibrate.cc
  tools/cmd_correct_depth.cc
  tools/cmd_rectify.cc
  tools/cmd_register.cc
  tools/cmd_fuse.cc
  tools/cmd_study.cc
)
target_link_libraries(rigcal PRIVATE rigcal_core gflags)
target_compile_options(rigcal PRIVATE ${RIGCAL_WARNINGS})
if(RIGCAL_PCH)
  target_precompile_headers(rigcal REUSE_FROM rigcal_core)
endif()

# The tests need googletest, which the main job does not install (scripts/setup.sh --tests does).
option(RIGCAL_TESTS "build the tests (needs googletest)" ON)
if(RIGCAL_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Benchmarks: print figures, never run as tests.
add_executable(bench_detect tools/bench_detect.cc)
target_link_libraries(bench_detect PRIVATE rigcal_core)
target_compile_options(bench_detect PRIVATE ${RIGCAL_WARNINGS})

add_executable(bench_fuse tools/bench_fuse.cc)
target_link_libraries(bench_fuse PRIVATE rigcal_core)
target_compile_options(bench_fuse PRIVATE ${RIGCAL_WARNINGS})

add_executable(bench_stereo tools/bench_stereo.cc)
target_link_libraries(bench_stereo PRIVATE rigcal_core)
target_compile_options(bench_stereo PRIVATE ${RIGCAL_WARNINGS})

# The registration benchmark compares with cv::rgbd::registerDepth (libopencv-contrib-dev).
if(TARGET opencv_rgbd)
  add_executable(bench_register tools/bench_register.cc)
  target_link_libraries(bench_register PRIVATE rigcal_core opencv_rgbd)
  target_compile_options(bench_register PRIVATE ${RIGCAL_WARNINGS})
else()
  message(STATUS "opencv_rgbd not found: bench_register is not built (install libopencv-contrib-dev)")
endif()
