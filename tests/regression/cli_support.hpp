// Support code shared by the end-to-end tests of the `thicken` executable (test_cli.cpp,
// test_analyze.cpp, test_checkpoint.cpp, test_campaign.cpp): finding the binary next to the
// tests directory (<build>/tests/test_x → <build>/thicken), running it in a directory (or
// in the background) and capturing its status and output, small HDF5 reading helpers, and
// the comparison of two run files bit for bit.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace thicken_test {

inline std::string dirname_of(const std::string& p) {
  const auto k = p.find_last_of('/');
  return k == std::string::npos ? "." : p.substr(0, k);
}

inline std::string thicken_exe() {
  const std::string self = ::testing::internal::GetArgvs().at(0);
  char buf[4096];
  const std::string guess = dirname_of(self) + "/../thicken";
  if (!realpath(guess.c_str(), buf)) return guess;
  return buf;
}

// A new directory /tmp/<prefix>_XXXXXX ("" if it cannot be made).
inline std::string make_temp_dir(const std::string& prefix) {
  std::string tmpl = "/tmp/" + prefix + "_XXXXXX";
  return mkdtemp(tmpl.data()) ? tmpl : "";
}

// Removes a test's directory, or keeps it (and says so) after a failure.
inline void remove_temp_dir(const std::string& dir, bool keep, const char* tag) {
  if (dir.empty()) return;
  if (keep) std::printf("[%s] kept %s for inspection\n", tag, dir.c_str());
  else if (std::system(("rm -rf '" + dir + "'").c_str()) != 0) std::printf("[%s] could not remove %s\n", tag, dir.c_str());
}

inline bool exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The test process has initialised MPI (tests/mpi/mpi_main.cpp); a child inheriting the
// singleton's environment could try to join that job. Start children without it.
inline void drop_mpi_environment() {
  std::vector<std::string> names;
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    for (const char* prefix : {"OMPI_", "PMIX_", "OPAL_", "ORTE_", "PMI_", "HYDRA_"})
      if (kv.rfind(prefix, 0) == 0) names.push_back(kv.substr(0, kv.find('=')));
  }
  for (const std::string& n : names) unsetenv(n.c_str());
}

struct Result {
  int status;
  std::string output;
};

// `cd dir && [launcher] 'exe' args > log 2>&1`: the exit status (or -1 when a signal ended
// it) and the output read back from log.
inline Result run_thicken(const std::string& dir, const std::string& exe, const std::string& args,
                          const std::string& log, const std::string& launcher = "") {
  const std::string cmd = "cd '" + dir + "' && " + (launcher.empty() ? "" : launcher + " ") + "'" + exe + "' " +
                          args + " > '" + log + "' 2>&1";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(log)};
}

// Starts `cd dir && exec [launcher] 'exe' args > log 2>&1` in the background (log relative to
// dir); the pid is that of thicken itself, or of the launcher.
inline pid_t start_thicken(const std::string& dir, const std::string& exe, const std::string& args,
                           const std::string& log, const std::string& launcher = "") {
  const std::string cmd = "cd '" + dir + "' && exec " + (launcher.empty() ? "" : launcher + " ") + "'" + exe + "' " +
                          args + " > '" + log + "' 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Exit status of a child, or 128 + signal when a signal ended it.
inline int wait_for(pid_t pid) {
  int raw = 0;
  waitpid(pid, &raw, 0);
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
}

// Polls until pred() holds (true) or the child exits or 60 s pass (false).
template <class Pred>
bool wait_until(pid_t pid, Pred pred) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    int raw;
    if (waitpid(pid, &raw, WNOHANG) == pid) return pred();  // reaped; caller must not wait again
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

// ---- HDF5 reading helpers --------------------------------------------------------------

// Whether the object at path exists; every prefix must exist (H5Lexists on a missing
// parent is an error).
inline bool h5_has(hid_t f, const std::string& path) {
  std::size_t k = 0;
  while (true) {
    k = path.find('/', k + 1);
    if (H5Lexists(f, path.substr(0, k).c_str(), H5P_DEFAULT) <= 0) return false;
    if (k == std::string::npos) return true;
  }
}

// A float64 dataset of any shape, flattened; empty when it cannot be opened.
inline std::vector<double> h5_read(hid_t f, const std::string& path) {
  std::vector<double> v;
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d < 0) return v;
  const hid_t sp = H5Dget_space(d);
  v.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
  if (!v.empty()) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  return v;
}

// The string attribute `name` of the object at obj (relative to loc), or `missing`.
inline std::string h5_text(hid_t loc, const std::string& obj, const std::string& name,
                           const std::string& missing = "") {
  const hid_t a = H5Aopen_by_name(loc, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) return missing;
  const hid_t t = H5Aget_type(a);
  std::string out;
  if (H5Tis_variable_str(t) > 0) {  // variable-length (this version's strings)
    char* text = nullptr;
    if (H5Aread(a, t, &text) >= 0 && text) out = text;
    if (text) H5free_memory(text);
  } else {
    std::vector<char> buf(H5Tget_size(t) + 1, '\0');
    H5Aread(a, t, buf.data());
    out = buf.data();
  }
  H5Tclose(t);
  H5Aclose(a);
  return out;
}

// ---- Run files compared bit for bit -------------------------------------------------

// The links of an HDF5 group (its datasets are read with h5_read).
inline std::vector<std::string> links(hid_t f, const std::string& group) {
  std::vector<std::string> out;
  hid_t g = H5Gopen2(f, group.c_str(), H5P_DEFAULT);
  if (g < 0) return out;
  H5G_info_t info;
  H5Gget_info(g, &info);
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char name[256];
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT);
    out.push_back(name);
  }
  H5Gclose(g);
  return out;
}

struct RunData {
  std::map<std::string, std::vector<double>> series;  // /timeseries without wall_time
  std::vector<std::string> snapshots;
  std::map<std::string, std::vector<double>> last;    // the last snapshot's particle data
  std::string state;
};

inline RunData read_run(const std::string& path) {
  RunData r;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return r;
  for (const std::string& c : links(f, "/timeseries"))
    if (c != "wall_time") r.series[c] = h5_read(f, "/timeseries/" + c);  // wall clock differs
  r.snapshots = links(f, "/snapshots");
  if (!r.snapshots.empty()) {
    const std::string last = "/snapshots/" + std::to_string(r.snapshots.size() - 1) + "/";
    for (const char* k : {"position", "velocity", "omega", "orientation", "contacts/xi_t", "contacts/fn"})
      r.last[k] = h5_read(f, last + k);
  }
  r.state = h5_text(f, ".", "state");
  H5Fclose(f);
  return r;
}

inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Every column and the last snapshot equal bit for bit; the steps are 0, 1, 2, ... once each.
inline void expect_identical(const RunData& ref, const RunData& got) {
  ASSERT_FALSE(ref.series.empty());
  ASSERT_EQ(ref.series.size(), got.series.size());
  const std::size_t rows = ref.series.at("step").size();
  for (const auto& [name, a] : ref.series) {
    const std::vector<double>& b = got.series.at(name);
    EXPECT_EQ(a.size(), b.size()) << name << ": row counts differ";
    if (same_bits(a, b)) continue;
    std::size_t k = 0;
    while (k < std::min(a.size(), b.size()) && std::memcmp(&a[k], &b[k], sizeof(double)) == 0) ++k;
    ADD_FAILURE() << name << " differs first at row " << k << " of " << rows;
  }
  const std::vector<double>& step = got.series.at("step");
  for (std::size_t k = 0; k < step.size(); ++k)
    if (step[k] != double(k)) {
      ADD_FAILURE() << "row " << k << " holds step " << step[k] << " (duplicated or missing steps)";
      break;
    }
  EXPECT_EQ(ref.snapshots, got.snapshots);
  for (const auto& [name, a] : ref.last) EXPECT_TRUE(same_bits(a, got.last.at(name))) << "last snapshot " << name;
  EXPECT_EQ(got.state, "completed");
}

}  // namespace thicken_test
