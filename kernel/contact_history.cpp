#include "kernel/contact_history.hpp"

#include <stdexcept>

namespace vd {

ContactHistory::ContactHistory(std::size_t initial_capacity) {
  std::size_t cap = 16;
  while (cap < initial_capacity) cap *= 2;
  slots_.assign(cap, Entry{kEmpty, 0, {0, 0, 0}});
}

Vec3& ContactHistory::touch(PairKey key, std::uint64_t step) {
  if (key == kEmpty) throw std::logic_error("ContactHistory: reserved key");
  // load factor <= 1/2 keeps linear-probe chains short
  if (2 * (size_ + 1) > slots_.size()) grow();
  std::size_t i = home(key);
  const std::size_t mask = slots_.size() - 1;
  while (slots_[i].key != kEmpty && slots_[i].key != key) i = (i + 1) & mask;
  if (slots_[i].key == kEmpty) {
    slots_[i] = Entry{key, step, {0, 0, 0}};
    ++size_;
  } else if (slots_[i].last_step + 1 < step) {
    slots_[i].shear = {0, 0, 0};  // the pair separated since: a new contact
  }
  slots_[i].last_step = step;
  return slots_[i].shear;
}

const Vec3* ContactHistory::find(PairKey key) const {
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = home(key);; i = (i + 1) & mask) {
    if (slots_[i].key == key) return &slots_[i].shear;
    if (slots_[i].key == kEmpty) return nullptr;
  }
}

bool ContactHistory::erase(PairKey key) {
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = home(key);
  while (slots_[i].key != key) {
    if (slots_[i].key == kEmpty) return false;
    i = (i + 1) & mask;
  }
  // backward-shift deletion: move later members of the chain into the hole when their
  // home position does not lie cyclically in (hole, j]
  std::size_t hole = i;
  for (std::size_t j = (i + 1) & mask; slots_[j].key != kEmpty; j = (j + 1) & mask) {
    const std::size_t h = home(slots_[j].key);
    const bool stays = (hole <= j) ? (hole < h && h <= j) : (hole < h || h <= j);
    if (!stays) {
      slots_[hole] = slots_[j];
      hole = j;
    }
  }
  slots_[hole].key = kEmpty;
  --size_;
  return true;
}

void ContactHistory::sweep(std::uint64_t step) {
  // collect first: erasing shifts entries, which would disturb a scan in progress
  dead_.clear();
  for (const Entry& e : slots_)
    if (e.key != kEmpty && e.last_step != step) dead_.push_back(e.key);
  for (PairKey k : dead_) erase(k);
}

void ContactHistory::clear() {
  for (Entry& e : slots_) e.key = kEmpty;
  size_ = 0;
}

std::vector<ContactHistory::Entry> ContactHistory::entries() const {
  std::vector<Entry> out;
  out.reserve(size_);
  for (const Entry& e : slots_)
    if (e.key != kEmpty) out.push_back(e);
  return out;
}

void ContactHistory::grow() {
  std::vector<Entry> old;
  old.swap(slots_);
  slots_.assign(old.size() * 2, Entry{kEmpty, 0, {0, 0, 0}});
  size_ = 0;
  const std::size_t mask = slots_.size() - 1;
  for (const Entry& e : old) {
    if (e.key == kEmpty) continue;
    std::size_t i = home(e.key);
    while (slots_[i].key != kEmpty) i = (i + 1) & mask;
    slots_[i] = e;
    ++size_;
  }
}

}  // namespace vd
