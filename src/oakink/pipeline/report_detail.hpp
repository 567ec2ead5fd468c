#pragma once
// Internals of the repository report (pipeline/report.hpp), shared by its files, one concept
// each: report_data.cpp (the numbers, from the repository alone), report_document.cpp (the
// document written twice, HTML and Markdown), report_pictures.cpp (the renderings) and
// report.cpp (the sections, in order). Not part of the module's interface.
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "oakink/core/progress.hpp"
#include "oakink/geom/mesh.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/pipeline/report.hpp"
#include "oakink/render/image.hpp"

namespace oakink::pipeline::report_detail {

// ---------------------------------------------------------------- data (report_data.cpp)
const std::vector<std::string>& stage_order();   // build_stages(): oak, ink, tink, quality, gen, report
const std::vector<ink::Intent>& all_intents();   // use, hold, lift-up, hand-out, receive
bool is_transferred(const ink::Interaction& x);

// ---------------------------------------------------------------- document (report_document.cpp)
std::string fmt(double v, int digits = 2);
std::string html_escape(const std::string& s);
// "k v, k v" of a stage record's counts (floats with one decimal).
std::string stage_summary(const nlohmann::json& counts);
// Writes the whole file; throws IOError when it cannot.
void write_text(const std::filesystem::path& path, const std::string& text);

// A small table written both as HTML and as Markdown.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string html() const {
    std::ostringstream o;
    o << "<table><thead><tr>";
    for (const auto& h : header) o << "<th>" << html_escape(h) << "</th>";
    o << "</tr></thead><tbody>\n";
    for (const auto& r : rows) {
      o << "<tr>";
      for (const auto& c : r) o << "<td>" << html_escape(c) << "</td>";
      o << "</tr>\n";
    }
    o << "</tbody></table>\n";
    return o.str();
  }
  std::string markdown() const {
    std::ostringstream o;
    o << "|";
    for (const auto& h : header) o << " " << h << " |";
    o << "\n|";
    for (std::size_t i = 0; i < header.size(); ++i) o << (i == 0 ? "---|" : "---:|");
    o << "\n";
    for (const auto& r : rows) {
      o << "|";
      for (const auto& c : r) o << " " << c << " |";
      o << "\n";
    }
    return o.str();
  }
};

// The report document: sections of text, tables and pictures, written twice.
struct Document {
  std::ostringstream html, md;
  void heading(const std::string& text, int level = 2) {
    html << "<h" << level << ">" << html_escape(text) << "</h" << level << ">\n";
    md << "\n" << std::string(std::size_t(level), '#') << " " << text << "\n\n";
  }
  void paragraph(const std::string& text) {
    html << "<p>" << html_escape(text) << "</p>\n";
    md << text << "\n\n";
  }
  void table(const Table& t) {
    html << t.html();
    md << t.markdown() << "\n";
  }
  void image(const std::string& rel, const std::string& caption) {
    html << "<figure><img src=\"" << html_escape(rel) << "\" alt=\"" << html_escape(caption) << "\"><figcaption>"
         << html_escape(caption) << "</figcaption></figure>\n";
    md << "![" << caption << "](" << rel << ")\n\n*" << caption << "*\n\n";
  }
};

// ---------------------------------------------------------------- pictures (report_pictures.cpp)
std::string short_id(const std::string& id, std::size_t max = 34);
// Scatter plot of a 2-D embedding: colour per group (light grey for group -1, drawn first);
// `big` points drawn larger with a ring.
render::Image scatter(const Eigen::MatrixXd& Y, const std::vector<int>& group, const std::vector<bool>& big, int size);

}  // namespace oakink::pipeline::report_detail
