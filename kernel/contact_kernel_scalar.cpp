// The scalar reference contact kernel, and the ContactList's padding.
#include "kernel/contact_kernel_impl.hpp"

namespace vd {

namespace {
struct ScalarOps {
  using Real = double;
  using Index = std::int64_t;
  static constexpr std::size_t width = 1;
  static Index load_index(const std::int64_t* p) { return *p; }
  static Real gather(const double* base, Index i) { return base[i]; }
  static void scatter(Real v, double* base, Index i) { base[i] = v; }
  static void store(Real v, double* p) { *p = v; }
};
}  // namespace

void ContactList::reserve(std::size_t n) {
  if (i.size() >= n) return;
  for (auto* a : {&i, &j, &k, &m}) a->resize(n);
  for (auto* a : {&fx, &fy, &fz, &ux, &uy, &uz, &overlap, &power, &nx, &ny, &nz, &excess}) a->resize(n);
}

void ContactList::pad(std::size_t width) {
  padded_ = (count + width - 1) / width * width;
  reserve(padded_);
  for (std::size_t q = count; q < padded_; ++q) {
    i[q] = i[count - 1]; j[q] = j[count - 1]; k[q] = k[count - 1]; m[q] = m[count - 1];
  }
}

void contact_forces_scalar(const GrainState& g, const CoefficientArrays& c, double dt_s,
                         ContactList& list, ShearArrays& shear, Collision scheme) {
  if (scheme == Collision::resolved) contact_forces_impl<ScalarOps, Collision::resolved>(g, c, dt_s, list, shear);
  else contact_forces_impl<ScalarOps, Collision::verlet>(g, c, dt_s, list, shear);
}

}  // namespace vd
