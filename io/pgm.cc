#include "io/pgm.h"

#include <cctype>
#include <fstream>
#include <iterator>

#include "io/error.h"
#include "io/yaml_util.h"

namespace rigcal {
namespace {

// The next whitespace-separated header token, skipping '#' comments; -1 when there is none.
long HeaderNumber(const std::string& s, size_t* pos) {
  while (*pos < s.size()) {
    if (std::isspace(static_cast<unsigned char>(s[*pos]))) {
      ++*pos;
    } else if (s[*pos] == '#') {
      while (*pos < s.size() && s[*pos] != '\n') ++*pos;
    } else {
      break;
    }
  }
  long v = 0;
  bool any = false;
  while (*pos < s.size() && std::isdigit(static_cast<unsigned char>(s[*pos])) && v < 1000000) v = v * 10 + (s[(*pos)++] - '0'), any = true;
  return any ? v : -1;
}

}  // namespace

cv::Mat1w ReadPgm16(const std::string& path) {
  CheckReadableFile(path, "PGM depth map", 1ull << 31);
  std::ifstream in(path, std::ios::binary);
  const std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (s.size() < 2 || s[0] != 'P' || s[1] != '5') throw Error(path, "not a binary PGM (the file does not start with P5)");
  size_t pos = 2;
  const long w = HeaderNumber(s, &pos), h = HeaderNumber(s, &pos), maxval = HeaderNumber(s, &pos);
  if (w <= 0 || h <= 0 || maxval <= 0 || w > kMaxImageSide || h > kMaxImageSide || maxval > 65535)
    throw Error(path, "PGM header is not 'P5 width height maxval' with sizes in 1.." + std::to_string(kMaxImageSide) + " and maxval in 1..65535");
  if (maxval < 256) throw Error(path, "8-bit PGM (maxval " + std::to_string(maxval) + "): raw depth or disparity needs 16 bits");
  if (pos >= s.size() || !std::isspace(static_cast<unsigned char>(s[pos]))) throw Error(path, "PGM header does not end in a whitespace");
  ++pos;
  const size_t need = static_cast<size_t>(w) * static_cast<size_t>(h) * 2;
  if (s.size() - pos < need)
    throw Error(path, "PGM is truncated: " + std::to_string(s.size() - pos) + " bytes of pixels, " + std::to_string(need) + " needed");
  cv::Mat1w out(static_cast<int>(h), static_cast<int>(w));
  size_t above = 0, above_swapped = 0;
  for (long i = 0; i < w * h; ++i) {
    const unsigned char hi = static_cast<unsigned char>(s[pos + 2 * i]), lo = static_cast<unsigned char>(s[pos + 2 * i + 1]);
    const uint16_t v = static_cast<uint16_t>((hi << 8) | lo), swapped = static_cast<uint16_t>((lo << 8) | hi);
    out(static_cast<int>(i / w), static_cast<int>(i % w)) = v;
    above += v > maxval;
    above_swapped += swapped > maxval;
  }
  if (above > 0 && above_swapped == 0)
    throw Error(path, std::to_string(above) + " values exceed the header's maxval " + std::to_string(maxval) +
                          " and none would with their bytes swapped: the pixels are little-endian, PGM is big-endian");
  if (above > 0) throw Error(path, std::to_string(above) + " values exceed the header's maxval " + std::to_string(maxval));
  return out;
}

}  // namespace rigcal
