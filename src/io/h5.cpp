#include "h5.hpp"
#include <sys/stat.h>

namespace thicken::h5 {

std::vector<double> flat(const std::vector<Vec2>& v) {
  std::vector<double> out(2 * v.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    out[2 * k] = v[k].x();
    out[2 * k + 1] = v[k].y();
  }
  return out;
}

std::vector<Vec2> unflat(const std::vector<double>& v) {
  std::vector<Vec2> out(v.size() / 2);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = Vec2(v[2 * k], v[2 * k + 1]);
  return out;
}

bool exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

}  // namespace thicken::h5
