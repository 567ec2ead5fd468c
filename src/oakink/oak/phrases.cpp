#include "oakink/oak/phrases.hpp"

#include <algorithm>

#include "oakink/core/errors.hpp"

namespace oakink::oak {

std::string to_string(PhraseKind k) { return k == PhraseKind::Function ? "function" : "hand-action"; }

PhraseKind parse_phrase_kind(const std::string& s) {
  std::string n = normalize_name(s);
  if (n == "function") return PhraseKind::Function;
  if (n == "hand action" || n == "handaction") return PhraseKind::HandAction;
  throw InvalidInputError("unknown phrase kind '" + s + "': expected 'function' or 'hand-action'");
}

namespace {

std::vector<Phrase> builtin_phrases() {
  const auto F = PhraseKind::Function, H = PhraseKind::HandAction;
  const auto P = Origin::Paper, T = Origin::Toolkit;
  return {
      // Function phrases of the paper (supp. Table). "flow in/out sth" is two phrases here.
      {"contain sth", F, P, "contain_sth", {}},
      {"cover sth", F, P, "cover_sth", {}},
      {"pump out sth", F, P, "pump_out_sth", {}},
      {"cut sth", F, P, "cut_sth", {}},
      {"stab sth", F, P, "stab_sth", {}},
      {"flow in sth", F, P, "flow_in_sth", {"flow in/out sth"}},
      {"flow out sth", F, P, "flow_out_sth", {"flow in/out sth"}},
      {"tighten sth", F, P, "tighten_sth", {}},
      {"loosen sth", F, P, "loosen_sth", {}},
      {"clamp sth", F, P, "clamp_sth", {}},
      {"brush sth", F, P, "brush_sth", {}},
      {"trigger sth", F, P, "trigger_sth", {}},
      {"observe sth", F, P, "observe_sth", {}},
      {"point to sth", F, P, "point_to_sth", {}},
      {"shear sth", F, P, "shear_sth", {}},
      {"attach to sth", F, P, "attach_to_sth", {}},
      {"connect sth", F, P, "connect_to_sth", {"connect to sth"}},
      {"knock sth", F, P, "knock_sth", {}},
      {"spray sth", F, P, "spray_sth", {}},
      {"no function", F, P, "no_function", {"none", "no function sth"}},
      // Hand-action phrases of the paper.
      {"hold by sth", H, P, "held_by_hand", {"held by sth", "hold by hand", "held by hand"}},
      {"screwed by sth", H, P, "screwed/unscrewed_by_hand", {"screwed by hand"}},
      {"unscrewed by sth", H, P, "screwed/unscrewed_by_hand", {"unscrewed by hand"}},
      {"pressed by sth", H, P, "pressed/unpressed_by_hand", {"pressed by hand", "press by sth"}},
      {"handled by sth", H, P, "", {"handled by hand", "handle by sth"}},
      {"plug by sth", H, P, "plugged/unplugged_by_hand", {"plugged by sth", "plugged by hand"}},
      {"unplug by sth", H, P, "plugged/unplugged_by_hand", {"unplugged by sth", "unplugged by hand"}},
      {"squeeze by sth", H, P, "squeezed/unsqueezed_by_hand", {"squeezed by sth", "squeezed by hand"}},
      {"pour out by sth", H, P, "", {"poured out by sth", "poured out by hand"}},
      // Released toolkit only (oikit ATTRIBUTE_PHRASES), not in the paper's table.
      {"secure sth", F, T, "secure_sth", {}},
      {"control sth", F, T, "control_sth", {}},
      {"illuminate sth", F, T, "illuminate_sth", {}},
      {"draw sth", F, T, "draw_sth", {}},
      {"pulled by sth", H, T, "pulled_by_hand", {"pulled by hand", "pull by sth"}},
  };
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.size() >= prefix.size() && s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

Vocabulary Vocabulary::builtin() {
  Vocabulary v;
  for (auto& p : builtin_phrases()) v.phrases_.push_back(std::move(p));
  return v;
}

const Phrase* Vocabulary::find(const std::string& name) const& {
  std::string n = normalize_name(name);
  for (const auto& p : phrases_)
    if (p.name == n) return &p;
  return nullptr;
}

std::vector<const Phrase*> Vocabulary::try_resolve(const std::string& spelling) const {
  std::string n = normalize_name(spelling);
  if (n.empty()) return {};
  if (const Phrase* p = find(n)) return {p};
  std::vector<const Phrase*> out;
  for (const auto& p : phrases_) {
    bool hit = !p.toolkit.empty() && normalize_name(p.toolkit) == n;
    for (const auto& a : p.aliases) hit = hit || normalize_name(a) == n;
    if (hit) out.push_back(&p);
  }
  if (!out.empty()) return out;
  // The toolkit groups "attach_to_<thing>" / "connect_to_<thing>" under their prefix.
  if (starts_with(n, "attach to ")) return {find("attach to sth")};
  if (starts_with(n, "connect to ")) return {find("connect sth")};
  return {};
}

std::vector<const Phrase*> Vocabulary::resolve(const std::string& spelling) const& {
  auto out = try_resolve(spelling);
  if (out.empty())
    throw ConsistencyError("unknown attribute phrase '" + spelling +
                           "': list the known ones with `oakink oak phrases` or add it first");
  return out;
}

std::vector<std::string> Vocabulary::canonicalize(const std::vector<std::string>& spellings) const {
  std::vector<std::string> out;
  for (const auto& s : spellings)
    for (const Phrase* p : resolve(s))
      if (std::find(out.begin(), out.end(), p->name) == out.end()) out.push_back(p->name);
  return out;
}

void Vocabulary::check_addable(const Phrase& phrase) const {
  std::string n = normalize_name(phrase.name);
  if (n.empty()) throw InvalidInputError("an attribute phrase needs a non-empty name");
  auto hit = try_resolve(n);
  if (!hit.empty()) throw ConsistencyError("attribute phrase '" + n + "' already exists (as '" + hit[0]->name + "')");
  for (const auto& a : phrase.aliases) {
    if (normalize_name(a).empty()) throw InvalidInputError("attribute phrase '" + n + "' has an empty alias");
    auto h = try_resolve(a);
    if (!h.empty())
      throw ConsistencyError("alias '" + a + "' of phrase '" + n + "' already means '" + h[0]->name + "'");
  }
  if (!phrase.toolkit.empty() && !try_resolve(phrase.toolkit).empty())
    throw ConsistencyError("toolkit spelling '" + phrase.toolkit + "' of phrase '" + n + "' is already taken");
}

void Vocabulary::add(Phrase phrase) {
  check_addable(phrase);
  phrase.name = normalize_name(phrase.name);
  phrases_.push_back(std::move(phrase));
}

}  // namespace oakink::oak
