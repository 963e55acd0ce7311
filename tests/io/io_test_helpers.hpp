// Shared pieces of the I/O tests: scratch directories, hand-made states, file surgery.
#pragma once

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "grancyl/scene.hpp"
#include "grancyl/simulation.hpp"

namespace grancyl::iotest {

// A fresh directory per test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "." + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    path_ = std::filesystem::temp_directory_path() /
            ("grancyl-io-" + std::to_string(::getpid()) + "-" + name);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// A tmpfs of `size` (e.g. "200k") mounted in `dir` while alive; mounted() is false where
// mounting is not permitted (not root), and the test should GTEST_SKIP.
class TinyDisk {
 public:
  TinyDisk(const std::filesystem::path& dir, const char* size) : dir_(dir) {
    std::filesystem::create_directories(dir_);
    const std::string opts = std::string("size=") + size;
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, opts.c_str()) == 0;
    if (!mounted_) error_ = std::strerror(errno);
  }
  ~TinyDisk() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }

 private:
  std::filesystem::path dir_;
  bool mounted_ = false;
  std::string error_;
};

inline Scene small_scene() {
  Scene s = default_scene();
  s.drum.diameter = 14;
  s.drum.length = 12;
  s.fill.n = 600;  // fits the validator's packing limit (716)
  s.threads = 1;
  return s;
}

// A state with arbitrary bit patterns (including awkward doubles) in every array.
inline SimulationState random_state(std::size_t n, std::size_t contacts, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-10, 10);
  SimulationState s;
  Particles& p = s.particles;
  for (auto* v :
       {&p.x,        &p.y,           &p.z,   &p.vx,  &p.vy,  &p.vz,    &p.wx,    &p.wy,
        &p.wz,       &p.fx,          &p.fy,  &p.fz,  &p.tx,  &p.ty,    &p.tz,    &p.diameter,
        &p.inv_mass, &p.inv_inertia, &p.uwx, &p.uwy, &p.uwz, &s.ref_x, &s.ref_y, &s.ref_z}) {
    v->resize(n);
    for (double& d : *v) d = u(rng);
  }
  if (n > 3) {
    p.x[0] = -0.0;
    p.x[1] = 5e-324;  // smallest subnormal
    p.x[2] = 0.1 + 0.2;
    p.y[0] = std::numeric_limits<double>::max();
  }
  p.species.resize(n);
  p.id.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.species[i] = static_cast<std::uint8_t>(rng() % 2);
    p.id[i] = static_cast<std::uint32_t>(n - 1 - i);
  }
  for (std::size_t k = 0; k < contacts; ++k) {
    s.contacts.push_back({static_cast<std::uint32_t>(rng() % n),
                          static_cast<std::uint32_t>(rng() % n), u(rng), u(rng), u(rng)});
  }
  s.step = 123456789012;
  s.time = u(rng);
  s.omega = u(rng);
  s.phase = u(rng);
  s.wall_angle = -u(rng);
  for (std::size_t k = 0; k < contacts / 2; ++k)
    s.wall_contacts.push_back({static_cast<std::uint32_t>(rng() % n),
                               static_cast<std::uint32_t>(rng() % 5000), u(rng), u(rng), u(rng)});
  s.grow = 0.75;
  return s;
}

inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

inline void truncate_to(const std::filesystem::path& p, double fraction) {
  const auto size = std::filesystem::file_size(p);
  std::filesystem::resize_file(p, static_cast<std::uintmax_t>(size * fraction));
}

}  // namespace grancyl::iotest
