// Constants for plugins, which compile as C++17 (docs/ABI.md) and so have no
// std::numbers. The host, built as C++20, uses std::numbers::pi.
#pragma once

namespace sb::math {

inline constexpr double PI = 3.14159265358979323846;
inline constexpr double TAU = 2 * PI;

}  // namespace sb::math
