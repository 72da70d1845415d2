#pragma once
// Name generators for typed test suites: the suite's instances are named after their types
// (MeshOf/P2 rather than MeshOf/2), and each TYPED_TEST_SUITE gets the third argument that
// Clang's -Wpedantic asks of the variadic macro.

#include <string>

namespace efg::test {

/// Names each type by its static `name` (weights, FEM elements).
class NamedTypes {
public:
  template <class T>
  static std::string GetName(int) {
    return T::name;
  }
};

/// Names a polynomial basis by its dimension and order.
class BasisNames {
public:
  template <class B>
  static std::string GetName(int) {
    return std::to_string(B::dim) + "d_order" + std::to_string(B::order);
  }
};

}  // namespace efg::test
