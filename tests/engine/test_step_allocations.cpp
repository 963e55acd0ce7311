// "No allocation in the step loop": once a run has warmed up (its buffers sized, with
// headroom, by the first neighbour-list builds), steps allocate nothing from the heap, the
// list rebuilds among them included. Counted by replacing the global operator new for this
// executable: any C++ allocation on any thread (OpenMP's workers too) while counting counts;
// malloc called from C code (libgomp's own) is not seen. The engine has no over-aligned types,
// so the aligned forms, left to the library, are not used.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "sim_helpers.hpp"

namespace {

std::atomic<bool> counting{false};
std::atomic<long> allocations{0};

// Apart, and never inlined, so that a debugger can stop at each allocation counted:
//   gdb -ex 'break allocation_counted' -ex run --args test_step_allocations
[[gnu::noinline]] void allocation_counted() {
  allocations.fetch_add(1);
}

void* counted_alloc(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) allocation_counted();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

}  // namespace

void* operator new(std::size_t n) {
  return counted_alloc(n);
}
void* operator new[](std::size_t n) {
  return counted_alloc(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace {

using grancyl::Scene;
using grancyl::Simulation;

// A turning drum with a flowing bed: contacts form and break, the list is rebuilt every few
// steps. Each specialisation of the force kernel has its own buffers.
Scene drum(int threads) {
  Scene s = grancyl::default_scene();
  s.drum.diameter = 14;
  s.drum.length = 12;
  s.fill.n = 900;
  s.threads = threads;
  return s;
}

// Allocations during `steps` steps of a run already `warm` steps old.
long allocations_in(Simulation& sim, std::int64_t warm, std::int64_t steps) {
  sim.run(warm);
  const auto rebuilds_before = sim.neighbour_stats().rebuilds;
  allocations = 0;
  counting = true;
  sim.run(steps);
  counting = false;
  EXPECT_GT(sim.neighbour_stats().rebuilds - rebuilds_before, 10)
      << "the counted steps must rebuild";
  return allocations.load();
}

TEST(StepLoop, WarmStepsAllocateNothingOnOneThread) {
  Simulation sim(drum(1));
  EXPECT_EQ(allocations_in(sim, 3000, 3000), 0);
}

TEST(StepLoop, WarmStepsAllocateNothingOnTwoThreads) {
  Simulation sim(drum(2));
  EXPECT_EQ(allocations_in(sim, 3000, 3000), 0);
}

TEST(StepLoop, WarmStepsAllocateNothingInEveryKernelVariant) {
  Scene periodic = drum(2);
  periodic.drum.periodic = true;
  Scene plain = drum(2);
  plain.force.k_g = 0.0;  // no contact history
  Scene lattice = drum(2);
  lattice.drum.wall = grancyl::WallKind::kGrains;
  for (const auto& [name, scene] : {std::pair{"periodic", periodic}, std::pair{"k_g = 0", plain},
                                    std::pair{"lattice wall", lattice}}) {
    Simulation sim(scene);
    EXPECT_EQ(allocations_in(sim, 3000, 3000), 0) << name;
  }
}

// The counter itself: a test that could not fail would prove nothing.
TEST(StepLoop, TheCounterSeesAnAllocation) {
  allocations = 0;
  counting = true;
  void* p = ::operator new(64);  // called directly: a new-expression may be elided (C++14)
  counting = false;
  ::operator delete(p);
  EXPECT_EQ(allocations.load(), 1);
}

}  // namespace
