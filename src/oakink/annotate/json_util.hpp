#pragma once
// JSON pieces shared by the annotate files: matrices as lists of rows, and reading a JSON file
// with one clear error (the readers of io.hpp; Python's bare NaN / Infinity become null).
#include <Eigen/Dense>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "oakink/core/errors.hpp"

namespace oakink::annotate {

// A matrix (or a column vector) as a list of rows; values rounded to `round_to` when > 0.
template <class M>
nlohmann::json json_rows(const M& m, double round_to = 0) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < int(m.rows()); ++i) {
    nlohmann::json r = nlohmann::json::array();
    for (int j = 0; j < int(m.cols()); ++j)
      r.push_back(round_to > 0 ? std::round(double(m(i, j)) / round_to) * round_to : double(m(i, j)));
    rows.push_back(std::move(r));
  }
  return rows;
}

// A list of rows of `cols` numbers (null = NaN); `rows` >= 0 checks their count. Errors name `what`.
inline Eigen::MatrixXd rows_from_json(const nlohmann::json& j, int cols, const std::string& what, int rows = -1) {
  require(j.is_array() && (rows < 0 || int(j.size()) == rows),
          what + (rows < 0 ? " must be a list of rows" : " must be a list of " + std::to_string(rows) + " rows"));
  Eigen::MatrixXd M(int(j.size()), cols);
  for (std::size_t i = 0; i < j.size(); ++i) {
    require(j[i].is_array() && int(j[i].size()) == cols,
            what + ": row " + std::to_string(i) + " must have " + std::to_string(cols) + " values");
    for (int k = 0; k < cols; ++k) M(Eigen::Index(i), k) = j[i][k].is_null() ? NAN : j[i][k].get<double>();
  }
  return M;
}

// A JSON file parsed (IOError naming the file when it cannot be read or parsed). In io.cpp.
nlohmann::json read_json(const std::string& path);

}  // namespace oakink::annotate
