find_package(GTest REQUIRED)
include(GoogleTest)

# One gtest binary per library folder, mirroring the source tree.
# Suites whose fixture builds a whole calibration (SetUpTestSuite) run as one ctest entry, so that
# the fixture is built once instead of once per test process.
set(RIGCAL_SHARED_FIXTURES StagedDefault JointDefault VerticalShift)

function(rigcal_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rigcal_core GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${RIGCAL_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    RIGCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RIGCAL_BINARY="$<TARGET_FILE:rigcal>")
  set(exclude "")
  foreach(fixture ${RIGCAL_SHARED_FIXTURES})
    set(exclude "${exclude}:${fixture}.*")
  endforeach()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${exclude}" PROPERTIES TIMEOUT 600)
endfunction()

function(rigcal_fixture_tests target)
  foreach(fixture ${ARGN})
    add_test(NAME ${fixture} COMMAND ${target} --gtest_filter=${fixture}.*)
    set_tests_properties(${fixture} PROPERTIES TIMEOUT 900)
  endforeach()
endfunction()

rigcal_test(residuals_test
  residuals/camera_models_test.cc
  residuals/rigid_test.cc
  residuals/depth_model_test.cc
  residuals/depth_residual_test.cc
  residuals/geometry_test.cc
  residuals/cost_functions_test.cc
  residuals/sphere_test.cc
  residuals/sphere_depth_residual_test.cc)
rigcal_test(io_test
  test_util.cc
  io/calibration_file_test.cc
  io/dataset_test.cc
  io/simulate_test.cc
  io/spheres_file_test.cc
  io/detect_sphere_test.cc
  io/export_test.cc
  io/import_test.cc
  io/fuzz_findings_test.cc
  io/yaml_util_test.cc
  io/plot_test.cc
  io/markdown_html_test.cc
  io/capture_test.cc
  io/detect_test.cc
  io/rectification_test.cc
  io/ordered_stream_test.cc)
add_dependencies(io_test rigcal)
rigcal_test(solver_test
  test_util.cc
  solver/staged/depth_only_start_test.cc
  solver/staged/staged_test.cc
  solver/staged/staged_depth_test.cc
  solver/start/fast_start_test.cc
  solver/start/initial_start_test.cc
  solver/joint/joint_parts_test.cc
  solver/joint/frame_rejection_test.cc
  solver/joint/model_check_test.cc
  solver/uncertainty/marginal_covariance_test.cc
  solver/uncertainty/projection_uncertainty_test.cc
  solver/calibrate_test.cc
  solver/calibrate_targets_test.cc
  solver/depth_only_test.cc
  solver/real_captures_test.cc
  solver/real_like_scenarios_test.cc
  solver/options_test.cc
  solver/apply/apply_test.cc
  solver/apply/fuse_test.cc
  solver/sphere/dcct_test.cc
  solver/sphere/disparity_start_test.cc
  solver/sphere/radius_check_test.cc
  solver/evaluate/compare_test.cc
  solver/evaluate/check_test.cc
  solver/evaluate/scene_check_test.cc
  solver/evaluate/registration_sigmas_test.cc
  solver/evaluate/study_test.cc)
add_dependencies(solver_test rigcal)
rigcal_fixture_tests(solver_test StagedDefault JointDefault VerticalShift)
rigcal_test(tools_test
  test_util.cc
  tools/cli_test.cc
  tools/bad_input_test.cc
  tools/log_routing_test.cc
  ${CMAKE_SOURCE_DIR}/tools/log_routing.cc)
add_dependencies(tools_test rigcal)

# CALIB.report.html in headless Chromium (Selenium; scripts/setup.sh --tests installs both).
add_test(NAME ReportHtml.LoadsAndDrawsEveryPlotInChromium
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/report_browser_test.py $<TARGET_FILE:rigcal> ${PROJECT_SOURCE_DIR})
set_tests_properties(ReportHtml.LoadsAndDrawsEveryPlotInChromium PROPERTIES TIMEOUT 600)

# libFuzzer harnesses, one per file reader (scripts/sanitize.sh runs them on tests/fuzz/corpus/<name>).
if(RIGCAL_FUZZ)
  foreach(reader dataset corners calibration scenario study kalibr ros spheres)
    add_executable(fuzz_${reader} fuzz/fuzz_reader.cc)
    target_link_libraries(fuzz_${reader} PRIVATE rigcal_core)
    target_compile_definitions(fuzz_${reader} PRIVATE RIGCAL_FUZZ_TARGET="${reader}")
    target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
