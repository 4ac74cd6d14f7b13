// A simulation scenario: the true rig, the board, how board and wall frames are placed, the depth
// sensor's distortion and noise, and the rendering settings. Read from a FileStorage YAML file
// (datasets/scenarios/*.yaml, documented in datasets/scenarios/README.md); nothing about the sensors
// is fixed in code.
#pragma once

#include <string>
#include <vector>

#include "io/calibration.h"
#include "residuals/board.h"

namespace rigcal {

enum class SimulationLevel { kImage, kObservations };

// D(u, v) of the simulated depth sensor, before normalisation to RMS 1 over the map:
// constant + radial * r^2 + saddle * x y + waves * sin(2 pi u / period) cos(2 pi v / period), with x, y the
// pixel coordinates relative to the map centre divided by half the map width, r^2 = x^2 + y^2.
struct DepthPattern {
  double constant = 0.0;  // a pattern-free D: a correction by distance alone (a ToF sensor's offset)
  double radial = 1.0;
  double saddle = 0.0;
  double waves = 0.0;
  double wave_period_px = 160.0;
};

struct DepthSimulation {
  DepthPattern pattern;
  double min_mm = 400.0;  // measurement range of the sensor: outside it the map holds 0
  double max_mm = 4000.0;
  double noise_mm = 0.0;        // sigma = noise_mm + noise_mm_at_1m (Z / 1000 mm)^2
  double noise_mm_at_1m = 0.0;  // (structured light: error grows as Z^2)
  double hole_fraction = 0.0;   // random pixels without a measurement
  int edge_dropout_px = 0;      // no measurement within this many px of a depth discontinuity
  double background_mm = 3500.0;  // fronto-parallel background (ir frame) behind the board
  double noise_disparity = 0.0;   // kinect_disparity: Gaussian noise in disparity units (then noise_mm* unused)
  int dead_right_columns = 0;     // the map's rightmost columns never measure (a Kinect v1's 8)
  // The board printed on a larger flat panel (mm beyond the board's white margin on its left, right,
  // top and bottom, board frame -x, +x, -y, +y): the depth sees the whole panel.
  double panel_mm[4] = {0, 0, 0, 0};

  double SigmaMm(double z_mm) const { return noise_mm + noise_mm_at_1m * (z_mm / 1000.0) * (z_mm / 1000.0); }
};

struct BoardFrameSettings {
  std::string layout = "random";  // "random": rig-relative random poses; "hemisphere": planes on a hemisphere
  int count = 30;                 // random: number of board frames
  double min_mm = 500.0, max_mm = 2000.0;  // distance of the board centre from the left camera
  double max_tilt_deg = 45.0;     // board normal against the viewing ray
  double max_roll_deg = 20.0;     // in-plane rotation
  double ir_fraction = 0.5;       // random: share of frames aimed into the ir camera's view
  // hemisphere (the second paper's simulation): `planes` boards on a hemisphere of radius
  // `radius_mm` facing its centre, seen from `viewpoints` rig poses near the centre.
  int planes = 12;
  int viewpoints = 9;
  double radius_mm = 3000.0;
  double spread_deg = 40.0;       // planes lie within this angle of the hemisphere's axis
};

// Frames of a sphere target (issue 28, docs/spheres.md): one ball per frame, fully inside the left
// camera's view and the depth map. layout "cube": centres uniform in an axis-aligned cube of side
// `side_mm` centred `distance_mm` ahead of the left camera (the second seed's DCCT simulation);
// "random": along random rays of the left view at `distance_mm_range`.
struct SphereFrameSettings {
  int count = 0;
  double radius_mm = 120.0;
  std::string layout = "cube";
  double distance_mm = 2000.0, side_mm = 1500.0;
  double min_mm = 1000.0, max_mm = 4000.0;
  int outline_points = 100;        // observation level: outline points per camera and frame
  double outline_noise_px = -1.0;  // their Gaussian noise; < 0: observations.pixel_noise_px
};

// Frames of an ordinary scene for the stereo pair and the sensor (issue 29, docs/apply.md "Scene
// frames"): a floor, a back wall and a side wall with textures, and `objects` textured panels in front
// of them, every surface with its own noise texture (multi-scale, in mm on the surface, so a near
// surface shows its fine grain and a far one averages it). Stems "v000"...; each has left, right and
// depth images. A share `dark_share` of the panels is dark and returns no depth (a black or specular
// surface); the back wall lies at up to `max_mm`, beyond the sensor's range (the sensor then has
// nothing there, the stereo has).
struct SceneFrameSettings {
  int count = 0;
  double min_mm = 500.0, max_mm = 10000.0;  // the nearest panel's and the back wall's distance range
  int objects = 5;
  double dark_share = 0.2;
};

struct WallFrameSettings {
  int count = 0;
  double min_mm = 1000.0, max_mm = 3000.0;
  double max_tilt_deg = 8.0;
};

// Frames made inconsistent on purpose (tests of frame rejection, docs/joint.md "Frames left out"):
// in each kind, round(share x board frames) board frames (at least one when share > 0), chosen at
// random and disjoint across kinds.
//  moved_depth: the depth map shows the board moved by moved_mm (a random direction) from where the
//               cameras' corners put it (colour and depth not from the same moment);
//  right_pose:  the right camera sees the board at another pose (moved by moved_mm, turned by up to
//               5 deg): a stereo pair not from the same moment;
//  foreground:  an object at 60% of the board's distance covers a disc of the board in the depth map.
struct InconsistentFrames {
  double share = 0.0;
  std::vector<std::string> kinds = {"moved_depth", "right_pose", "foreground"};
  double moved_min_mm = 30.0, moved_max_mm = 200.0;
};

struct ImageSettings {
  int supersample = 4;     // samples per pixel side at edges of the pattern
  double blur_px = 0.6;    // Gaussian blur sigma
  double noise_grey = 2.0; // sensor noise sigma in grey levels (8 bit)
  double black = 25.0, white = 230.0, background = 120.0;
  double panel = 40.0;     // grey level of the panel around the board (DepthSimulation::panel_mm)
  // The squares' colours swapped (iai_kinect2's 5x7 print: white squares at the corners; only a
  // board with cols + rows even stays a board of the contract's kind, numbered by geometry).
  bool inverted = false;
  // IR images as a projector-lit or ToF IR stream writes them: 16 bit, grey g -> ir_offset + ir_scale g,
  // and ir_speckles of the pixels saturated (65535). ir_bits 8: as the other cameras.
  int ir_bits = 8;
  double ir_scale = 16.0, ir_offset = 1000.0, ir_speckles = 0.0;
};

struct Scenario {
  std::string name;
  std::string path;  // file it was read from
  SimulationLevel level = SimulationLevel::kImage;
  BoardSpec board;
  RigCalibration rig;  // the true rig; rig.depth holds shift, W and unit (D is made from `depth.pattern`)
  DepthSimulation depth;
  BoardFrameSettings board_frames;
  WallFrameSettings wall_frames;
  SphereFrameSettings sphere_frames;
  SceneFrameSettings scene_frames;
  ImageSettings image;
  InconsistentFrames inconsistent;
  double pixel_noise_px = 0.3;  // observation level: Gaussian noise of corner observations
  bool ir_images = true;        // cameras.ir.images: false makes a depth-only sensor (no ir corners or images)
};

// Throws rigcal::Error naming the file and the key for anything missing, unknown or inconsistent.
Scenario ReadScenario(const std::string& path);

// The simulated D map of the scenario, normalised as rigcal normalises D (RMS 1 over the map,
// mean >= 0), of the depth image's size (the ir camera's).
cv::Mat1f MakeDepthPattern(const DepthPattern& pattern, int width, int height);

}  // namespace rigcal
