#pragma once
// The Oak taxonomy: two top classes (maniptool, functool) over WordNet-named categories
// (paper Sec. 3.1 and supp. Table: 33 names), plus the folder names of the released toolkit.
#include <optional>
#include <string>
#include <vector>

namespace oakink::oak {

// Top-level class of the taxonomy.
enum class TopClass {
  Maniptool,  // acts on other things: a handle and an end effector (mug, knife, drill)
  Functool,   // a self-contained function, no end effector needed (camera, headphones)
};
std::string to_string(TopClass c);
// Parses "maniptool" / "functool" (case-insensitive); throws InvalidInputError otherwise.
TopClass parse_top_class(const std::string& s);

// Where a vocabulary entry (category or phrase) comes from.
enum class Origin {
  Paper,    // listed in the OakInk paper
  Toolkit,  // only in the released toolkit / data (e.g. squeeze_tube, illuminate_sth)
  User,     // added by a user of this repository
};
std::string to_string(Origin o);
Origin parse_origin(const std::string& s);

struct Category {
  std::string name;                  // canonical, lowercase, spaces: "trigger sprayer"
  TopClass top_class = TopClass::Maniptool;
  std::string synset;                // WordNet synset name, e.g. "mug.n.04"
  std::string definition;            // one line
  std::vector<std::string> aliases;  // other spellings, e.g. released folder names "power_drill"
  Origin origin = Origin::Paper;
};

// Lowercase, '_' and '-' as spaces, runs of spaces collapsed, trimmed: "Power_Drill" -> "power drill".
std::string normalize_name(const std::string& s);
// A file-system-safe slug of a canonical name: "trigger sprayer" -> "trigger_sprayer".
std::string slug(const std::string& name);

// A set of categories with name and alias lookup.
class Taxonomy {
 public:
  // The 33 categories of the paper plus the toolkit-only "squeeze tube".
  static Taxonomy builtin();

  // These point into the taxonomy, so they are refused on a temporary one (a pointer from
  // `Taxonomy::builtin().find(c)` dangled at the end of the statement: ASan found it).
  const std::vector<Category>& categories() const& { return categories_; }
  const std::vector<Category>& categories() const&& = delete;
  // Resolves a name or alias (any case, '_' or ' '); nullptr when unknown.
  const Category* find(const std::string& name_or_alias) const&;
  const Category* find(const std::string& name_or_alias) const&& = delete;
  // As find(), but throws ConsistencyError naming the unknown category.
  const Category& at(const std::string& name_or_alias) const&;
  const Category& at(const std::string& name_or_alias) const&& = delete;
  // Adds a category. Throws ConsistencyError when its name or an alias is already taken
  // and InvalidInputError when the name is empty. The taxonomy is unchanged on error.
  void add(Category category);
  // Throws like add() would, without adding.
  void check_addable(const Category& category) const;

 private:
  std::vector<Category> categories_;
};

}  // namespace oakink::oak
