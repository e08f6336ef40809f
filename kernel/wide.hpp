// Two SIMD batches as one number type, for the contact law (hertz_mindlin.hpp is written on
// any number type). The resolved normal force is a chain of dependent velocity-Verlet
// sub-steps, each waiting for a square root: one batch at a time leaves the core idle
// between them. Two independent batches side by side fill those waits. Every operation applies the batch's own to each half, so a
// lane computes exactly what it computes in a single batch.
#pragma once

namespace vd {

template <class M>
struct WideMask {
  M lo, hi;
};
template <class M>
inline WideMask<M> operator&(const WideMask<M>& a, const WideMask<M>& b) { return {a.lo & b.lo, a.hi & b.hi}; }
template <class M>
inline WideMask<M> operator|(const WideMask<M>& a, const WideMask<M>& b) { return {a.lo | b.lo, a.hi | b.hi}; }

template <class B>
struct Wide {
  B lo, hi;
  Wide() = default;
  Wide(double v) : lo(v), hi(v) {}  // NOLINT: a constant, as the batch's own constructor
  Wide(const B& l, const B& h) : lo(l), hi(h) {}
};

#define VD_WIDE_ARITHMETIC(op)                                                                       \
  template <class B>                                                                                 \
  inline Wide<B> operator op(const Wide<B>& a, const Wide<B>& b) { return {a.lo op b.lo, a.hi op b.hi}; }
VD_WIDE_ARITHMETIC(+)
VD_WIDE_ARITHMETIC(-)
VD_WIDE_ARITHMETIC(*)
VD_WIDE_ARITHMETIC(/)
#undef VD_WIDE_ARITHMETIC

#define VD_WIDE_COMPARISON(op)                                                     \
  template <class B>                                                               \
  inline auto operator op(const Wide<B>& a, const Wide<B>& b) {                    \
    return WideMask<decltype(a.lo op b.lo)>{a.lo op b.lo, a.hi op b.hi};          \
  }
VD_WIDE_COMPARISON(<)
VD_WIDE_COMPARISON(>)
VD_WIDE_COMPARISON(<=)
VD_WIDE_COMPARISON(>=)
VD_WIDE_COMPARISON(==)
VD_WIDE_COMPARISON(!=)
#undef VD_WIDE_COMPARISON

template <class B, class M>
inline Wide<B> select(const WideMask<M>& c, const Wide<B>& a, const Wide<B>& b) {
  return {select(c.lo, a.lo, b.lo), select(c.hi, a.hi, b.hi)};
}
template <class M>
inline bool all(const WideMask<M>& c) { return all(c.lo) && all(c.hi); }
template <class B>
inline Wide<B> sqrt(const Wide<B>& a) { return {sqrt(a.lo), sqrt(a.hi)}; }
template <class B>
inline Wide<B> abs(const Wide<B>& a) { return {abs(a.lo), abs(a.hi)}; }

}  // namespace vd
