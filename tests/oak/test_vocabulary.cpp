// Taxonomy and attribute phrases: the paper's lists, WordNet synsets, the released toolkit's
// spellings, and validated extension.
#include <gtest/gtest.h>

#include <regex>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/oak/phrases.hpp"
#include "oakink/oak/taxonomy.hpp"

namespace oak = oakink::oak;

TEST(Taxonomy, HasThePapersThirtyThreeCategoriesWithTheirTopClass) {
  // Supp. Table of the paper (FACTS section 5), verbatim.
  const std::vector<std::string> maniptool = {"knife", "screwdriver", "hammer", "wrench", "toothbrush", "pen",
                                              "frying pan", "drill", "pincer", "scissors", "stapler", "mug",
                                              "teapot", "cup", "can", "box", "bowl", "wineglass", "cylinder bottle",
                                              "trigger sprayer", "lotion bottle"};
  const std::vector<std::string> functool = {"eyeglasses", "headphones", "binoculars", "game controller", "lightbulb",
                                             "camera", "flashlight", "mouse", "phone", "apple", "banana", "donut"};
  oak::Taxonomy t = oak::Taxonomy::builtin();
  EXPECT_EQ(maniptool.size() + functool.size(), 33u);
  int paper = 0;
  for (const auto& c : t.categories()) paper += c.origin == oak::Origin::Paper;
  EXPECT_EQ(paper, 33);
  for (const auto& n : maniptool) {
    const oak::Category* c = t.find(n);
    ASSERT_NE(c, nullptr) << n;
    EXPECT_EQ(c->name, n);
    EXPECT_EQ(c->top_class, oak::TopClass::Maniptool) << n;
    EXPECT_EQ(c->origin, oak::Origin::Paper);
  }
  for (const auto& n : functool) {
    const oak::Category* c = t.find(n);
    ASSERT_NE(c, nullptr) << n;
    EXPECT_EQ(c->top_class, oak::TopClass::Functool) << n;
  }
}

TEST(Taxonomy, EveryCategoryHasASynsetAndADefinition) {
  const std::regex synset(R"([a-z_]+\.n\.[0-9]{2})");
  std::set<std::string> names;
  const oak::Taxonomy taxonomy = oak::Taxonomy::builtin();
  for (const auto& c : taxonomy.categories()) {
    EXPECT_TRUE(std::regex_match(c.synset, synset)) << c.name << ": " << c.synset;
    EXPECT_GT(c.definition.size(), 10u) << c.name;
    EXPECT_EQ(c.definition.find('\n'), std::string::npos);
    EXPECT_TRUE(names.insert(c.name).second);
  }
  oak::Taxonomy t = oak::Taxonomy::builtin();
  EXPECT_EQ(t.at("mug").synset, "mug.n.04");
  EXPECT_EQ(t.at("knife").synset, "knife.n.01");
  EXPECT_EQ(t.at("mouse").synset, "mouse.n.04");      // the computer mouse, not the rodent
  EXPECT_EQ(t.at("banana").synset, "banana.n.02");    // the fruit, not the tree
  EXPECT_EQ(t.at("hammer").synset, "hammer.n.02");    // the hand tool
}

TEST(Taxonomy, ResolvesTheReleasedFolderNames) {
  oak::Taxonomy t = oak::Taxonomy::builtin();
  // OakBase folders (oikit/oak_base.py) and OakInk-Shape categories (oikit/oi_shape/utils.py).
  const std::vector<std::pair<std::string, std::string>> folders = {
      {"power_drill", "drill"},         {"scissor", "scissors"},           {"lotion_bottle", "lotion bottle"},
      {"lotion_pump", "lotion bottle"}, {"trigger_sprayer", "trigger sprayer"}, {"cylinder_bottle", "cylinder bottle"},
      {"bottle", "cylinder bottle"},    {"frying_pan", "frying pan"},      {"fryingpan", "frying pan"},
      {"game_controller", "game controller"}, {"gamecontroller", "game controller"}, {"cameras", "camera"},
      {"marker", "pen"},                {"squeeze_tube", "squeeze tube"},  {"squeezable", "squeeze tube"},
      {"Mug", "mug"},                   {"  wine-glass ", "wineglass"},
  };
  for (const auto& [folder, name] : folders) {
    const oak::Category* c = t.find(folder);
    ASSERT_NE(c, nullptr) << folder;
    EXPECT_EQ(c->name, name) << folder;
  }
  EXPECT_EQ(t.at("squeeze_tube").origin, oak::Origin::Toolkit);
  EXPECT_EQ(t.find("toaster"), nullptr);
  EXPECT_THROW(t.at("toaster"), oakink::ConsistencyError);
}

// What points into a taxonomy is refused on a temporary one, at compile time: the pointer of
// `Taxonomy::builtin().find(c)` dangled at the end of its statement (ASan found one in
// build-repo's scan options).
template <class T>
concept FindsOnTemporary = requires(const T& t) { static_cast<const T&&>(t).find(std::string()); };
template <class T>
concept AtOnTemporary = requires(const T& t) { static_cast<const T&&>(t).at(std::string()); };
template <class T>
concept CategoriesOfTemporary = requires(const T& t) { static_cast<const T&&>(t).categories(); };
template <class T>
concept FindsOnLvalue = requires(const T& t) { t.find(std::string()); t.at(std::string()); t.categories(); };
template <class T>
concept ResolvesOnTemporary = requires(const T& t) { static_cast<const T&&>(t).resolve(std::string()); };
template <class T>
concept PhrasesOfTemporary = requires(const T& t) { static_cast<const T&&>(t).phrases(); };
static_assert(!FindsOnTemporary<oak::Taxonomy> && !AtOnTemporary<oak::Taxonomy> &&
              !CategoriesOfTemporary<oak::Taxonomy>);
static_assert(FindsOnLvalue<oak::Taxonomy>);
static_assert(!FindsOnTemporary<oak::Vocabulary> && !ResolvesOnTemporary<oak::Vocabulary> &&
              !PhrasesOfTemporary<oak::Vocabulary>);
static_assert(requires(const oak::Vocabulary& v) { v.find(std::string()); v.resolve(std::string()); v.phrases(); });

TEST(Taxonomy, AddingValidatesAndLeavesItUnchangedOnError) {
  oak::Taxonomy t = oak::Taxonomy::builtin();
  std::size_t n = t.categories().size();
  EXPECT_THROW(t.add({"Mug", oak::TopClass::Maniptool, "mug.n.04", "again", {}, oak::Origin::User}), oakink::ConsistencyError);
  EXPECT_THROW(t.add({"spatula", oak::TopClass::Maniptool, "spatula.n.01", "x", {"power_drill"}, oak::Origin::User}),
               oakink::ConsistencyError);
  EXPECT_THROW(t.add({"", oak::TopClass::Maniptool, "x.n.01", "x", {}, oak::Origin::User}), oakink::InvalidInputError);
  EXPECT_THROW(t.add({"spatula", oak::TopClass::Maniptool, "", "x", {}, oak::Origin::User}), oakink::InvalidInputError);
  EXPECT_EQ(t.categories().size(), n);
  t.add({"Spatula", oak::TopClass::Maniptool, "spatula.n.02", "a turner with a broad flat blade", {"turner"}, oak::Origin::User});
  EXPECT_EQ(t.categories().size(), n + 1);
  EXPECT_EQ(t.at("turner").name, "spatula");
  EXPECT_EQ(oak::parse_top_class("FuncTool"), oak::TopClass::Functool);
  EXPECT_THROW(oak::parse_top_class("tool"), oakink::InvalidInputError);
}

TEST(Phrases, HasThePapersPhrasesWithTheirKind) {
  oak::Vocabulary v = oak::Vocabulary::builtin();
  const std::vector<std::string> function = {"contain sth", "cover sth", "pump out sth", "cut sth", "stab sth",
                                             "flow in sth", "flow out sth", "tighten sth", "loosen sth", "clamp sth",
                                             "brush sth", "trigger sth", "observe sth", "point to sth", "shear sth",
                                             "attach to sth", "connect sth", "knock sth", "spray sth", "no function"};
  const std::vector<std::string> hand = {"hold by sth",  "screwed by sth", "unscrewed by sth", "pressed by sth", "handled by sth",
                                         "plug by sth",  "unplug by sth",  "squeeze by sth",   "pour out by sth"};
  for (const auto& p : function) {
    const oak::Phrase* q = v.find(p);
    ASSERT_NE(q, nullptr) << p;
    EXPECT_EQ(q->kind, oak::PhraseKind::Function) << p;
    EXPECT_EQ(q->origin, oak::Origin::Paper) << p;
  }
  for (const auto& p : hand) {
    const oak::Phrase* q = v.find(p);
    ASSERT_NE(q, nullptr) << p;
    EXPECT_EQ(q->kind, oak::PhraseKind::HandAction) << p;
  }
  int paper = 0;
  for (const auto& p : v.phrases()) paper += p.origin == oak::Origin::Paper;
  EXPECT_EQ(paper, int(function.size() + hand.size()));
  // "flow in/out sth" of the paper stands for both.
  auto flow = v.resolve("flow in/out sth");
  ASSERT_EQ(flow.size(), 2u);
  EXPECT_EQ(flow[0]->name, "flow in sth");
  EXPECT_EQ(flow[1]->name, "flow out sth");
}

TEST(Phrases, ResolvesEveryReleasedToolkitSpelling) {
  oak::Vocabulary v = oak::Vocabulary::builtin();
  // oikit/oak_base.py ATTRIBUTE_PHRASES, verbatim, with the canonical phrase(s) each means.
  const std::vector<std::pair<std::string, std::vector<std::string>>> released = {
      {"contain_sth", {"contain sth"}},       {"cover_sth", {"cover sth"}},
      {"pump_out_sth", {"pump out sth"}},     {"cut_sth", {"cut sth"}},
      {"stab_sth", {"stab sth"}},             {"flow_out_sth", {"flow out sth"}},
      {"flow_in_sth", {"flow in sth"}},       {"secure_sth", {"secure sth"}},
      {"tighten_sth", {"tighten sth"}},       {"loosen_sth", {"loosen sth"}},
      {"control_sth", {"control sth"}},       {"clamp_sth", {"clamp sth"}},
      {"brush_sth", {"brush sth"}},           {"trigger_sth", {"trigger sth"}},
      {"observe_sth", {"observe sth"}},       {"illuminate_sth", {"illuminate sth"}},
      {"point_to_sth", {"point to sth"}},     {"shear_sth", {"shear sth"}},
      {"attach_to_sth", {"attach to sth"}},   {"connect_to_sth", {"connect sth"}},
      {"knock_sth", {"knock sth"}},           {"spray_sth", {"spray sth"}},
      {"draw_sth", {"draw sth"}},             {"no_function", {"no function"}},
      {"held_by_hand", {"hold by sth"}},      {"pulled_by_hand", {"pulled by sth"}},
      {"pressed/unpressed_by_hand", {"pressed by sth"}},
      {"screwed/unscrewed_by_hand", {"screwed by sth", "unscrewed by sth"}},
      {"plugged/unplugged_by_hand", {"plug by sth", "unplug by sth"}},
      {"squeezed/unsqueezed_by_hand", {"squeeze by sth"}},
      // The toolkit groups suffixed spellings under their prefix.
      {"attach_to_wall", {"attach to sth"}},  {"connect_to_usb", {"connect sth"}},
  };
  EXPECT_EQ(released.size(), 30u + 2u);
  for (const auto& [spelling, expected] : released) {
    auto got = v.resolve(spelling);
    std::vector<std::string> names;
    for (const auto* p : got) names.push_back(p->name);
    EXPECT_EQ(names, expected) << spelling;
  }
  for (const char* extra : {"secure sth", "control sth", "illuminate sth", "draw sth", "pulled by sth"})
    EXPECT_EQ(v.find(extra)->origin, oak::Origin::Toolkit) << extra;
  EXPECT_EQ(v.find("illuminate sth")->kind, oak::PhraseKind::Function);
  EXPECT_EQ(v.find("pulled by sth")->kind, oak::PhraseKind::HandAction);
}

TEST(Phrases, UnknownSpellingsAreRefusedAndListsAreCanonicalised) {
  oak::Vocabulary v = oak::Vocabulary::builtin();
  EXPECT_THROW(v.resolve("teleport sth"), oakink::ConsistencyError);
  EXPECT_THROW(v.resolve(""), oakink::ConsistencyError);
  auto names = v.canonicalize({"Cut_Sth", "cut sth", "screwed/unscrewed_by_hand", "held by sth"});
  EXPECT_EQ(names, (std::vector<std::string>{"cut sth", "screwed by sth", "unscrewed by sth", "hold by sth"}));
}

TEST(Phrases, AddingValidatesAndLeavesItUnchangedOnError) {
  oak::Vocabulary v = oak::Vocabulary::builtin();
  std::size_t n = v.phrases().size();
  EXPECT_THROW(v.add({"cut_sth", oak::PhraseKind::Function, oak::Origin::User, "", {}}), oakink::ConsistencyError);
  EXPECT_THROW(v.add({"grate sth", oak::PhraseKind::Function, oak::Origin::User, "", {"held_by_hand"}}),
               oakink::ConsistencyError);
  EXPECT_THROW(v.add({" ", oak::PhraseKind::Function, oak::Origin::User, "", {}}), oakink::InvalidInputError);
  EXPECT_EQ(v.phrases().size(), n);
  v.add({"grate sth", oak::PhraseKind::Function, oak::Origin::User, "grate_sth", {"grate"}});
  EXPECT_EQ(v.resolve("grate_sth")[0]->name, "grate sth");
  EXPECT_EQ(v.resolve("grate")[0]->name, "grate sth");
  EXPECT_EQ(oak::parse_phrase_kind("hand-action"), oak::PhraseKind::HandAction);
}
