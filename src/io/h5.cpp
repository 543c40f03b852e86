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

herr_t Id::close() {
  if (id_ < 0) return 0;
  const hid_t id = std::exchange(id_, -1);
  switch (H5Iget_type(id)) {
    case H5I_FILE: return H5Fclose(id);
    case H5I_GROUP: return H5Gclose(id);
    case H5I_DATASET: return H5Dclose(id);
    case H5I_ATTR: return H5Aclose(id);
    case H5I_DATASPACE: return H5Sclose(id);
    case H5I_DATATYPE: return H5Tclose(id);
    case H5I_GENPROP_LST: return H5Pclose(id);
    default: return H5Idec_ref(id);
  }
}

bool exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

// HDF5's file drivers describe a failed read or write as "..., errno = 28, error message =
// 'No space left on device', ...".
std::string os_error() {
  std::string found;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD,
           [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
             const std::string d = e->desc ? e->desc : "";
             const std::string key = "error message = '";
             const auto k = d.find(key);
             if (k == std::string::npos) return 0;
             const auto end = d.find('\'', k + key.size());
             *static_cast<std::string*>(out) = d.substr(k + key.size(), end - k - key.size());
             return 1;
           },
           &found);
  return found;
}

}  // namespace thicken::h5
