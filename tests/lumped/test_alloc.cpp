#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "lumped/model.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

// Counts every heap allocation of this test binary. GCC 12 at -O1 takes these replacements for a
// mismatched new/free pair; they are the replaceable global operators, matched by definition.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace stiffmap::lumped {
namespace {

TEST(Allocation, EvaluatingPosesAllocatesNothing) {
  const Model model(mechanism::table1());
  Data data;
  evaluate(model, data, {0, 0.55, 0});
  const long before = g_allocations.load();
  EXPECT_GT(before, 0);  // the counter sees this binary's allocations
  int reachable = 0;
  for (double x = -0.3; x <= 0.3; x += 0.01)
    for (double y = 0.3; y <= 0.8; y += 0.01)
      reachable += evaluate(model, data, {x, y, 0}) == mechanism::Reason::Reachable;
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_GT(reachable, 100);
}

}  // namespace
}  // namespace stiffmap::lumped
