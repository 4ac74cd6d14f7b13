// The checked FileStorage readers: duplicate keys found in block and flow mappings (OpenCV keeps one
// value silently), whole numbers within their ranges.
#include "io/yaml_util.h"

#include <gtest/gtest.h>

namespace rigcal {
namespace {

TEST(YamlUtil, FindsKeysGivenTwice) {
  // Nothing twice: the same key in sibling mappings, list items and flow maps is fine.
  EXPECT_EQ(FindDuplicateKey("%YAML:1.0\n---\nboard:\n   cols: 9\n   rows: 6\ncameras:\n   left: { model: pinhole, width: 640 }\n"
                             "   ir: { model: pinhole, width: 640 }\n"),
            "");
  EXPECT_EQ(FindDuplicateKey("observations:\n   -\n      camera: left\n      stem: \"000\"\n   -\n      camera: ir\n      stem: \"000\"\n"), "");
  EXPECT_EQ(FindDuplicateKey("- { camera: left, stem: a }\n- { camera: left, stem: b }\n"), "");
  // A flow map over several lines, its last key on a line of its own.
  EXPECT_EQ(FindDuplicateKey("cameras:\n   left:  { model: pinhole, fx: 900.,\n            distortion: [ 0.1, 0.2 ] }\n"
                             "   right: { model: pinhole, fx: 900.,\n            distortion: [ 0.1, 0.2 ] }\n"),
            "");
  // Twice: block keys at one level, in a nested block, in a flow map, in one list item; comments
  // and quoted text do not count.
  EXPECT_EQ(FindDuplicateKey("board:\n   cols: 9\n   cols: 8\n"), "board.cols");
  EXPECT_EQ(FindDuplicateKey("depth:\n   unit_mm: 1.\nboard:\n   rows: 6\ndepth:\n   unit_mm: 2.\n"), "depth");
  EXPECT_EQ(FindDuplicateKey("cameras:\n   left: { model: pinhole, width: 640, width: 320 }\n"), "cameras.left.width");
  EXPECT_EQ(FindDuplicateKey("observations:\n   -\n      camera: left\n      camera: ir\n"), "observations.camera");
  EXPECT_EQ(FindDuplicateKey("a: 1 # a: 2\nb: \"a: 3\"\n"), "");
}

}  // namespace
}  // namespace rigcal
