#pragma once
// One name table per enum, the only place its names are spelled. Beside the enum, in its
// own namespace (found by argument-dependent lookup):
//
//   enum class Quantization { kNearest, kFloor, kCeil };
//   constexpr auto EnumNames(Quantization) {
//     return std::to_array<EnumName<Quantization>>(
//         {{Quantization::kNearest, "nearest"}, {Quantization::kFloor, "floor"}, ...});
//   }
//
// Then NameOf(q) gives the name, ParseEnum<Quantization>("floor") the value, and
// EnumChoices<Quantization>() the message text "nearest, floor or ceil". Files, messages,
// outputs and `pulsevs keys` all read the same table.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pulsevs {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

// The name of e in its table; "?" for a value the table lacks (a corrupted value).
template <class E>
constexpr const char* NameOf(E e) {
  for (const EnumName<E>& n : EnumNames(E{})) {
    if (n.value == e) return n.name;
  }
  return "?";
}

// The value named `name` (exact spelling), or nullopt.
template <class E>
constexpr std::optional<E> ParseEnum(std::string_view name) {
  for (const EnumName<E>& n : EnumNames(E{})) {
    if (name == n.name) return n.value;
  }
  return std::nullopt;
}

// Every name, in table order.
template <class E>
std::vector<std::string> EnumNameList() {
  std::vector<std::string> out;
  for (const EnumName<E>& n : EnumNames(E{})) out.emplace_back(n.name);
  return out;
}

// Every name at its value's index (names[static_cast<size_t>(e)]: a table whose values are
// 0 to n - 1, in any order; "?" at an index the table lacks), for a column of codes.
template <class E>
std::vector<std::string> EnumNamesByValue() {
  std::vector<std::string> out;
  for (const EnumName<E>& n : EnumNames(E{})) {
    const auto i = static_cast<std::size_t>(n.value);
    if (i >= out.size()) out.resize(i + 1, "?");
    out[i] = n.name;
  }
  return out;
}

// "a, b or c" (for "expected a, b or c, got 'x'").
inline std::string ChoicesText(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) s += i + 1 == names.size() ? " or " : ", ";
    s += names[i];
  }
  return s;
}

template <class E>
std::string EnumChoices() {
  return ChoicesText(EnumNameList<E>());
}

// A table that extends another enum's table (the same names for the shared values) with
// entries of its own: `Base` values map to `E` by their underlying value's name lookup
// through `map`.
template <class E, class Base, std::size_t N, std::size_t M>
constexpr std::array<EnumName<E>, N + M> ExtendNames(const std::array<EnumName<Base>, N>& base,
                                                     E (*map)(Base),
                                                     const std::array<EnumName<E>, M>& extra) {
  std::array<EnumName<E>, N + M> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = {map(base[i].value), base[i].name};
  for (std::size_t i = 0; i < M; ++i) out[N + i] = extra[i];
  return out;
}

}  // namespace pulsevs
