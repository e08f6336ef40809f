// The contact-history hash table on its own.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "kernel/contact_history.hpp"

namespace vd {
namespace {

TEST(ContactHistory, PairKeyIsOrderIndependent) {
  EXPECT_EQ(pair_key(3, 7), pair_key(7, 3));
  EXPECT_NE(pair_key(3, 7), pair_key(3, 8));
  EXPECT_NE(pair_key(1, 2), pair_key(2, 2));
}

TEST(ContactHistory, InsertFindEraseKeepsValues) {
  ContactHistory h;
  h.touch(pair_key(1, 2), 0) = {1, 2, 3};
  h.touch(pair_key(5, 9), 0) = {4, 5, 6};
  ASSERT_NE(h.find(pair_key(2, 1)), nullptr);
  EXPECT_EQ(h.find(pair_key(2, 1))->y, 2);
  EXPECT_EQ(h.find(pair_key(9, 5))->z, 6);
  EXPECT_EQ(h.find(pair_key(1, 9)), nullptr);
  // touching an existing key returns the stored value, not a fresh zero
  EXPECT_EQ(h.touch(pair_key(1, 2), 1).x, 1);
  EXPECT_TRUE(h.erase(pair_key(1, 2)));
  EXPECT_FALSE(h.erase(pair_key(1, 2)));
  EXPECT_EQ(h.find(pair_key(1, 2)), nullptr);
  EXPECT_EQ(h.size(), 1u);
}

// Random inserts and erases against std::map, across many growths, with keys that share
// their low bits (the pattern of neighbouring ids) so that probe chains collide and wrap.
TEST(ContactHistory, MatchesStdMapUnderChurnAndGrowth) {
  ContactHistory h(16);
  std::map<PairKey, double> ref;
  std::mt19937_64 rng(42);
  const std::size_t start_capacity = h.capacity();
  for (int it = 0; it < 200000; ++it) {
    const std::uint32_t a = static_cast<std::uint32_t>(rng() % 300);
    const std::uint32_t b = static_cast<std::uint32_t>((rng() % 8) * 1024);  // clustered keys
    const PairKey k = pair_key(a, b + 1000);
    if (rng() % 3 == 0) {
      EXPECT_EQ(h.erase(k), ref.erase(k) == 1);
    } else {
      h.touch(k, 0).x = static_cast<double>(it);
      ref[k] = static_cast<double>(it);
    }
  }
  EXPECT_GT(h.capacity(), start_capacity);
  ASSERT_EQ(h.size(), ref.size());
  for (const auto& [k, v] : ref) {
    const Vec3* s = h.find(k);
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->x, v);
  }
  EXPECT_EQ(h.entries().size(), ref.size());
}

TEST(ContactHistory, SweepDropsOnlyPairsNotSeenThisStep) {
  ContactHistory h;
  for (std::uint32_t i = 0; i < 1000; ++i) h.touch(pair_key(i, i + 1), 7).x = i;
  for (std::uint32_t i = 0; i < 1000; i += 3) h.touch(pair_key(i, i + 1), 8);
  h.sweep(8);
  EXPECT_EQ(h.size(), 334u);
  for (std::uint32_t i = 0; i < 1000; ++i) {
    const Vec3* s = h.find(pair_key(i, i + 1));
    if (i % 3 == 0) {
      ASSERT_NE(s, nullptr);
      EXPECT_EQ(s->x, i);
    } else {
      EXPECT_EQ(s, nullptr);
    }
  }
}

// continuity is by consecutive steps: a pair not seen at the previous step starts afresh,
// even if sweep() has not yet collected its old entry
TEST(ContactHistory, ContactSeenAgainAfterAGapStartsFromZero) {
  ContactHistory h;
  h.touch(pair_key(1, 2), 10) = {1, 1, 1};
  EXPECT_EQ(h.touch(pair_key(1, 2), 11).x, 1);  // continued
  EXPECT_EQ(h.touch(pair_key(1, 2), 11).x, 1);  // seen twice in one step: still continued
  EXPECT_EQ(h.touch(pair_key(1, 2), 13).x, 0);  // missed step 12: a new contact
}

}  // namespace
}  // namespace vd
