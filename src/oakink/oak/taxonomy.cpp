#include "oakink/oak/taxonomy.hpp"

#include <algorithm>
#include <cctype>

#include "oakink/core/errors.hpp"

namespace oakink::oak {

std::string to_string(TopClass c) { return c == TopClass::Maniptool ? "maniptool" : "functool"; }

TopClass parse_top_class(const std::string& s) {
  std::string n = normalize_name(s);
  if (n == "maniptool") return TopClass::Maniptool;
  if (n == "functool") return TopClass::Functool;
  throw InvalidInputError("unknown top class '" + s + "': expected 'maniptool' or 'functool'");
}

std::string to_string(Origin o) {
  switch (o) {
    case Origin::Paper: return "paper";
    case Origin::Toolkit: return "toolkit";
    case Origin::User: return "user";
  }
  return "user";
}

Origin parse_origin(const std::string& s) {
  std::string n = normalize_name(s);
  if (n == "paper") return Origin::Paper;
  if (n == "toolkit") return Origin::Toolkit;
  if (n == "user") return Origin::User;
  throw InvalidInputError("unknown origin '" + s + "': expected paper, toolkit or user");
}

std::string normalize_name(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  bool space = false;
  for (unsigned char c : s) {
    if (c == '_' || c == '-' || std::isspace(c)) {
      space = !out.empty();
      continue;
    }
    if (space) out.push_back(' ');
    space = false;
    out.push_back(char(std::tolower(c)));
  }
  return out;
}

std::string slug(const std::string& name) {
  std::string out = normalize_name(name);
  for (char& c : out)
    if (c == ' ' || c == '/') c = '_';
  return out;
}

namespace {

// Definitions follow the WordNet glosses of the named synsets (shortened to one line).
// "game controller" and "squeeze tube" have no WordNet lemma; the nearest synset is named.
std::vector<Category> builtin_categories() {
  using T = TopClass;
  const T M = T::Maniptool, F = T::Functool;
  return {
      {"knife", M, "knife.n.01", "edge tool used as a cutting instrument; a pointed blade with a sharp edge and a handle", {}, Origin::Paper},
      {"screwdriver", M, "screwdriver.n.01", "a hand tool for driving screws; its tip fits into the head of a screw", {}, Origin::Paper},
      {"hammer", M, "hammer.n.02", "a hand tool with a heavy rigid head and a handle, used to deliver an impulsive force by striking", {}, Origin::Paper},
      {"wrench", M, "wrench.n.03", "a hand tool that is used to hold or twist a nut or bolt", {"spanner"}, Origin::Paper},
      {"toothbrush", M, "toothbrush.n.01", "small brush with a long handle, used to clean teeth", {"tooth brush"}, Origin::Paper},
      {"pen", M, "pen.n.01", "a writing implement with a point from which ink flows", {"marker"}, Origin::Paper},
      {"frying pan", M, "frying_pan.n.01", "a pan used for frying foods", {"fryingpan", "skillet", "frypan"}, Origin::Paper},
      {"drill", M, "drill.n.01", "a tool with a sharp point and cutting edges for making holes in hard materials, usually rotating rapidly", {"power drill", "electric drill"}, Origin::Paper},
      {"pincer", M, "pincer.n.01", "a hand tool for holding, consisting of a compound lever for grasping", {"pincers", "tweezers"}, Origin::Paper},
      {"scissors", M, "scissors.n.01", "an edge tool having two crossed pivoting blades", {"scissor"}, Origin::Paper},
      {"stapler", M, "stapler.n.01", "a machine that inserts staples into sheets of paper to fasten them together", {}, Origin::Paper},
      {"mug", M, "mug.n.04", "a drinking vessel with a handle, usually cylindrical", {}, Origin::Paper},
      {"teapot", M, "teapot.n.01", "pot for brewing tea; usually has a spout and a handle", {"tea pot"}, Origin::Paper},
      {"cup", M, "cup.n.01", "a small open container usually used for drinking", {}, Origin::Paper},
      {"can", M, "can.n.01", "airtight sealed metal container for food or drink", {"tin can", "tin"}, Origin::Paper},
      {"box", M, "box.n.01", "a (usually rectangular) container; may have a lid", {}, Origin::Paper},
      {"bowl", M, "bowl.n.03", "a dish that is round and open at the top for serving foods", {}, Origin::Paper},
      {"wineglass", M, "wineglass.n.01", "a glass that has a stem and in which wine is served", {"wine glass"}, Origin::Paper},
      {"cylinder bottle", M, "bottle.n.01", "a vessel for drinks or other liquids, typically cylindrical without handles, with a narrow capped neck", {"bottle"}, Origin::Paper},
      {"trigger sprayer", M, "atomizer.n.01", "a dispenser that turns a liquid into a fine mist, worked by a trigger", {"sprayer", "spray bottle"}, Origin::Paper},
      {"lotion bottle", M, "dispenser.n.01", "a container whose pump head dispenses the contents in prescribed amounts", {"lotion pump", "pump bottle"}, Origin::Paper},
      {"eyeglasses", F, "spectacles.n.01", "optical instrument: a frame that holds a pair of lenses for correcting defective vision", {"glasses", "spectacles"}, Origin::Paper},
      {"headphones", F, "earphone.n.01", "electro-acoustic transducer converting electric signals into sounds, held over the ears", {"headphone", "headset"}, Origin::Paper},
      {"binoculars", F, "binoculars.n.01", "an optical instrument designed for simultaneous use by both eyes", {"binocular", "field glasses"}, Origin::Paper},
      {"game controller", F, "joystick.n.02", "a hand-held input device with buttons and sticks for controlling a computer game", {"gamecontroller", "gamepad", "joystick"}, Origin::Paper},
      {"lightbulb", F, "light_bulb.n.01", "electric lamp: a glass housing containing a wire filament, screwed into a socket", {"light bulb", "bulb"}, Origin::Paper},
      {"camera", F, "camera.n.01", "equipment for taking photographs: a lightproof box with a lens at one end", {"cameras"}, Origin::Paper},
      {"flashlight", F, "flashlight.n.01", "a small portable battery-powered electric lamp", {"torch"}, Origin::Paper},
      {"mouse", F, "mouse.n.04", "a hand-operated electronic device that controls the coordinates of a cursor on a computer screen", {"computer mouse"}, Origin::Paper},
      {"phone", F, "cellular_telephone.n.01", "a hand-held mobile radiotelephone", {"cellphone", "cell phone", "mobile phone", "smartphone"}, Origin::Paper},
      {"apple", F, "apple.n.01", "fruit with red or yellow or green skin and sweet to tart crisp whitish flesh", {}, Origin::Paper},
      {"banana", F, "banana.n.02", "elongated crescent-shaped yellow fruit with soft sweet flesh", {}, Origin::Paper},
      {"donut", F, "doughnut.n.02", "a small ring-shaped friedcake", {"doughnut"}, Origin::Paper},
      // Released data only (OakBase `squeeze_tube`, OakInk-Shape `squeezable`); not in the paper's table.
      {"squeeze tube", M, "tube.n.01", "a collapsible tube with a screw cap from which a paste or cream is squeezed", {"squeezable", "tube"}, Origin::Toolkit},
  };
}

}  // namespace

Taxonomy Taxonomy::builtin() {
  Taxonomy t;
  for (auto& c : builtin_categories()) t.add(std::move(c));
  return t;
}

const Category* Taxonomy::find(const std::string& name_or_alias) const& {
  std::string n = normalize_name(name_or_alias);
  if (n.empty()) return nullptr;
  for (const auto& c : categories_)
    if (c.name == n) return &c;
  for (const auto& c : categories_)
    for (const auto& a : c.aliases)
      if (normalize_name(a) == n) return &c;
  return nullptr;
}

const Category& Taxonomy::at(const std::string& name_or_alias) const& {
  const Category* c = find(name_or_alias);
  if (!c)
    throw ConsistencyError("unknown category '" + name_or_alias +
                           "': list the known ones with `oakink oak categories` or add it first");
  return *c;
}

void Taxonomy::check_addable(const Category& category) const {
  std::string n = normalize_name(category.name);
  if (n.empty()) throw InvalidInputError("a category needs a non-empty name");
  if (category.synset.empty())
    throw InvalidInputError("category '" + n + "' needs a WordNet synset name (e.g. mug.n.04)");
  if (const Category* c = find(n))
    throw ConsistencyError("category '" + n + "' already exists (as '" + c->name + "')");
  for (const auto& a : category.aliases) {
    if (normalize_name(a).empty()) throw InvalidInputError("category '" + n + "' has an empty alias");
    if (normalize_name(a) == n) continue;
    if (const Category* c = find(a))
      throw ConsistencyError("alias '" + a + "' of category '" + n + "' already names category '" + c->name + "'");
  }
}

void Taxonomy::add(Category category) {
  check_addable(category);
  category.name = normalize_name(category.name);
  categories_.push_back(std::move(category));
}

}  // namespace oakink::oak
