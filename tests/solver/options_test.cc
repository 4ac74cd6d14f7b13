// Validate() of the option structs: the defaults are valid, each bad value is refused with a message
// naming what is wrong, and the ends of each documented range are accepted.
#include <functional>

#include <gtest/gtest.h>

#include "solver/apply/apply.h"
#include "solver/joint/joint_options.h"
#include "solver/staged/staged.h"

namespace rigcal {
namespace {

template <typename Options>
struct Case {
  const char* what;
  std::function<void(Options*)> change;
  const char* message;  // part of the message; nullptr = valid
};

template <typename Options>
void CheckCases(const std::vector<Case<Options>>& cases) {
  EXPECT_EQ(Options().Validate(), "") << "defaults";
  for (const auto& c : cases) {
    Options o;
    c.change(&o);
    const std::string why = o.Validate();
    if (!c.message) {
      EXPECT_EQ(why, "") << c.what;
    } else {
      EXPECT_NE(why.find(c.message), std::string::npos) << c.what << ": '" << why << "'";
    }
  }
}

TEST(Options, JointValidate) {
  using O = JointOptions;
  CheckCases<O>({
      {"corner loss scale 0", [](O* o) { o->corner_loss.scale = 0; }, "loss scales must be positive"},
      {"wall loss scale NaN", [](O* o) { o->wall_depth_loss.scale = NAN; }, "loss scales must be positive"},
      {"board loss scale -1", [](O* o) { o->board_depth_loss.scale = -1; }, "loss scales must be positive"},
      {"corner sigma 0", [](O* o) { o->corner_sigma_px = 0; }, "noise sigmas must be positive"},
      {"depth sigmas both 0", [](O* o) { o->depth_sigma_mm = 0, o->depth_sigma_mm_at_1m = 0; }, "noise sigmas must be positive"},
      {"depth sigma 0 alone", [](O* o) { o->depth_sigma_mm = 0; }, nullptr},
      {"depth sigma at 1 m negative", [](O* o) { o->depth_sigma_mm_at_1m = -0.1; }, "noise sigmas must be positive"},
      {"disparity sigma 0", [](O* o) { o->disparity_sigma = 0; }, "noise sigmas must be positive"},
      {"depth step 0", [](O* o) { o->depth_step_px = 0; }, "depth_step_px must be in 1..64"},
      {"depth step 1", [](O* o) { o->depth_step_px = 1; }, nullptr},
      {"depth step 64", [](O* o) { o->depth_step_px = 64; }, nullptr},
      {"depth step 65", [](O* o) { o->depth_step_px = 65; }, "depth_step_px must be in 1..64"},
      {"d cell 0", [](O* o) { o->d_cell_px = 0; }, "d_cell_px must be in 1..640"},
      {"d cell 1", [](O* o) { o->d_cell_px = 1; }, nullptr},
      {"d cell 641", [](O* o) { o->d_cell_px = 641; }, "d_cell_px must be in 1..640"},
      {"inset -1", [](O* o) { o->board_edge_inset_px = -1; }, "board_edge_inset_px must be >= 0"},
      {"regularisation 0", [](O* o) { o->d_regularisation = 0; }, nullptr},
      {"regularisation 1.5", [](O* o) { o->d_regularisation = 1.5; }, "d_regularisation must be in [0, 1]"},
      {"regularisation NaN", [](O* o) { o->d_regularisation = NAN; }, "d_regularisation must be in [0, 1]"},
      {"shift threshold 0", [](O* o) { o->undetermined_shift_px = 0; }, "undetermined thresholds must be positive"},
      {"shape threshold -1", [](O* o) { o->undetermined_shape = -1; }, "undetermined thresholds must be positive"},
      {"mode threshold 0", [](O* o) { o->undetermined_d_mode = 0; }, "undetermined thresholds must be positive"},
      {"iterations -1", [](O* o) { o->max_iterations = -1; }, "max_iterations must be in 0..100000"},
      {"iterations 0", [](O* o) { o->max_iterations = 0; }, nullptr},
      {"iterations 100001", [](O* o) { o->max_iterations = 100001; }, "max_iterations must be in 0..100000"},
      {"hold a known block", [](O* o) { o->hold = {"T_left_ir", "shift_v", "D"}; }, nullptr},
      {"hold an unknown block", [](O* o) { o->hold = {"T_left_ir", "lens"}; }, "unknown block to hold: 'lens'"},
  });
}

TEST(Options, StagedValidate) {
  using O = StagedOptions;
  CheckCases<O>({
      {"stereo model pinhole", [](O* o) { o->stereo_model = "pinhole"; }, nullptr},
      {"stereo model fisheye", [](O* o) { o->stereo_model = "fisheye"; }, nullptr},
      {"stereo model omni", [](O* o) { o->stereo_model = "omni"; }, "stereo model must be fisheye or pinhole"},
      {"min views 3", [](O* o) { o->min_views = 3; }, nullptr},
      {"min views 2", [](O* o) { o->min_views = 2; }, "min_views must be at least 3"},
      {"outlier factor 1", [](O* o) { o->outlier_view_factor = 1; }, "outlier_view_factor must be > 1"},
      {"shift step 0", [](O* o) { o->shift_step_px = 0; }, "shift search range and step must be positive"},
      {"shift search -1", [](O* o) { o->shift_search_px = -1; }, "shift search range and step must be positive"},
      {"wall grid 0", [](O* o) { o->wall_grid_px = 0; }, "wall_grid_px must be >= 1"},
      {"balance 1", [](O* o) { o->rectify_balance = 1; }, nullptr},
      {"balance 1.1", [](O* o) { o->rectify_balance = 1.1; }, "rectify balance must be in [0, 1]"},
      {"balance -0.1", [](O* o) { o->rectify_balance = -0.1; }, "rectify balance must be in [0, 1]"},
  });
}

TEST(Options, RegistrationValidate) {
  using O = RegistrationOptions;
  CheckCases<O>({
      {"max step 0", [](O* o) { o->max_step = 0; }, "max_step must be in (0, 1)"},
      {"max step 1", [](O* o) { o->max_step = 1; }, "max_step must be in (0, 1)"},
      {"max step NaN", [](O* o) { o->max_step = NAN; }, "max_step must be in (0, 1)"},
      {"max step 0.5", [](O* o) { o->max_step = 0.5; }, nullptr},
      {"guard 0 (off)", [](O* o) { o->occlusion_guard_px = 0; }, nullptr},
      {"guard 50", [](O* o) { o->occlusion_guard_px = 50; }, nullptr},
      {"guard 51", [](O* o) { o->occlusion_guard_px = 51; }, "occlusion_guard_px must be in [0, 50]"},
      {"guard -1", [](O* o) { o->occlusion_guard_px = -1; }, "occlusion_guard_px must be in [0, 50]"},
  });
}

}  // namespace
}  // namespace rigcal
