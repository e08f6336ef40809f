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

void ContactList::pad(std::size_t width) {
  while (count > 0 && i.size() % width != 0) {
    i.push_back(i[count - 1]); j.push_back(j[count - 1]);
    k.push_back(k[count - 1]); m.push_back(m[count - 1]);
  }
  for (auto* a : {&fx, &fy, &fz, &ux, &uy, &uz}) a->resize(i.size());
}

void contact_forces_scalar(const GrainState& g, const CoefficientArrays& c, double dt_s,
                           ContactList& list, ShearArrays& shear) {
  contact_forces_impl<ScalarOps>(g, c, dt_s, list, shear);
}

}  // namespace vd
