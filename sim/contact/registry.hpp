#pragma once
/// \file The contact laws of the simulator, one row each. The scene selects one by its key
/// (`contact.law`, docs/scene-format.md); every contact type (grain-grain, grain-platen, the
/// rigid cylinder and the membranes' grain contacts) then uses that law's kernel, built from
/// its pair of [materials.*] tables.
///
/// A law is a value type (see hertz_mindlin.hpp for the members a law has: key, summary,
/// keys, history_size, make/from_config, pair_constants, force, release, add_stored_energy,
/// normal_energy, tangential_stiffness, frequency, critical_time, critical_time_note,
/// describe, friction; the site kernels force_on_plane / _facet / _sphere are optional,
/// sites.hpp). The grain system dispatches on the variant once per force evaluation,
/// never per contact: the kernels inline into its loops.
#include <algorithm>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "sim/contact/hertz_mindlin.hpp"
#include "sim/contact/linear_spring_dashpot.hpp"
#include "sim/contact/sites.hpp"

namespace tx::sim::contact {

// ---- the registry: one row per law ----
using ContactLaw = std::variant<HertzMindlin, LinearSpringDashpot>;
// ----

/// Doubles of history per contact the largest law needs (storage of the grain system).
inline constexpr int kMaxHistory = []<std::size_t... I>(std::index_sequence<I...>) {
  int m = 0;
  ((m = std::max(m, std::variant_alternative_t<I, ContactLaw>::history_size)), ...);
  return m;
}
(std::make_index_sequence<std::variant_size_v<ContactLaw>>{});

/// Calls f(law_type_tag) for every law, in registry order: f(std::type_identity<Law>{}).
template <class F>
void for_each_law(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(std::type_identity<std::variant_alternative_t<I, ContactLaw>>{}), ...);
  }
  (std::make_index_sequence<std::variant_size_v<ContactLaw>>{});
}

/// "hertz_mindlin|..." (the scene's choices for contact.law).
inline std::string law_choices() {
  std::string out;
  for_each_law([&](auto t) {
    if (!out.empty()) out += "|";
    out += decltype(t)::type::key;
  });
  return out;
}

/// The law `key` for one pair type from the grains' table and the other side's. A key not in
/// the registry is an InternalError (the scene has checked it against law_choices()).
inline ContactLaw make_contact_law(std::string_view key, const ContactMaterial& grain, const ContactMaterial& other) {
  std::optional<ContactLaw> out;
  for_each_law([&](auto t) {
    using Law = typename decltype(t)::type;
    if (!out && key == Law::key) out = Law::from_config(grain, other);
  });
  if (!out) throw InternalError("contact law '" + std::string(key) + "' is not in the registry");
  return *out;
}

inline std::string_view law_key(const ContactLaw& law) {
  return std::visit([](const auto& l) { return std::decay_t<decltype(l)>::key; }, law);
}
inline double friction_of(const ContactLaw& law) {
  return std::visit([](const auto& l) { return l.friction; }, law);
}
inline void set_friction(ContactLaw& law, double mu) {
  std::visit([mu](auto& l) { l.friction = mu; }, law);
}

}  // namespace tx::sim::contact
