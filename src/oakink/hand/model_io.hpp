#pragma once
// Reading and writing hand model files and OakInk hand parameters.
//
// Formats:
// - MANO pickle (MANO_RIGHT.pkl / MANO_LEFT.pkl): read with the restricted unpickler in
//   pickle.hpp (nothing is executed); written back in the same Python 2 protocol-2 structure
//   (chumpy Select over Ch for shapedirs, scipy csc_matrix for J_regressor), so Python tools
//   with chumpy (smplx, manopth, manotorch) load it.
//   Left hands: smplx negates MANO_LEFT.pkl's shapedirs[:, 0, :] (it calls the file's sign a
//   bug); manotorch and manopth use the file as it is, and OakInk's annotations were made with
//   manotorch, so that is the default (LeftShapedirs::Manotorch). LeftShapedirs::Smplx
//   negates them; the model records it (HandModel::left_shapedirs_negated) and
//   save_mano_pickle undoes it, so files keep MANO's values. For non-zero shape the two give
//   left hands centimetres apart.
// - .oakhand (the project's own format), one file:
//     bytes 0-7   magic "OAKHAND1"
//     bytes 8-15  header length H, uint64 little-endian
//     bytes 16..  H bytes of UTF-8 JSON:
//                 {"format": "oakhand", "version": 1, "name": str, "side": "right"|"left",
//                  "tip_vertex_ids": [5 ints],
//                  "arrays": {NAME: {"dtype": "<f8"|"<i4", "shape": [..], "offset": int,
//                                    "nbytes": int, "crc32": int}, ...}}
//     then zero padding to a multiple of 8, then the data section: each array's raw
//     little-endian C-order bytes at data_start + offset (offsets are multiples of 8).
//   Arrays (HandModel layout, see model.hpp): v_template <f8 #Vx3, shapedirs <f8 3#Vx#S,
//   posedirs <f8 3#Vx135, J_regressor <f8 16x#V, weights <f8 #Vx16, parents <i4 16,
//   faces <i4 #Fx3, hands_components <f8 #Cx45, hands_mean <f8 45, vertex_regions <i4 #V|0,
//   anchor_vertices <i4 #Ax3, anchor_weights <f8 #Ax2. Doubles are stored bit-exact.
// - hand_param.pkl (released OakInk grasps): a Python 3 pickle (any protocol 0-5) of a
//   dict {pose: 48, shape: 10, tsl: 3} numpy arrays (float32 or float64).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "oakink/hand/model.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/hand/pickle.hpp"

namespace oakink::hand {

// Fingertip vertex ids (thumb, index, middle, ring, little) of MANO for a side
// (manotorch: 745, 317, 444, 556, 673; the left hand uses 445 for the middle tip).
std::array<int, 5> mano_tip_vertex_ids(Side side);

// The sign convention of a left MANO file's shapedirs[:, 0, :] (see above).
enum class LeftShapedirs { Manotorch, Smplx };
// "manotorch" | "smplx"; throws InvalidInputError naming both.
LeftShapedirs parse_left_shapedirs(const std::string& name);
const char* left_shapedirs_name(LeftShapedirs convention);
// The convention of loads that do not choose one: Manotorch unless set (the CLI's
// --left-shapedirs sets it for the whole run).
LeftShapedirs default_left_shapedirs();
void set_default_left_shapedirs(LeftShapedirs convention);

struct LoadOptions {
  std::optional<Side> side;                          // default: from the file name ("left" -> Left)
  std::optional<std::array<int, 5>> tip_vertex_ids;  // default: mano_tip_vertex_ids(side)
  std::optional<LeftShapedirs> left_shapedirs;       // a left MANO file's shapedirs; default default_left_shapedirs()
  bool validate = true;                              // run validate() (weights sum to 1, ...)
};

// Loads a hand model, detecting the format from the content (.oakhand magic, else pickle).
HandModel load_model(const std::string& path, const LoadOptions& options = {});
// Loads MANO_RIGHT.pkl / MANO_LEFT.pkl (or a MANO-structured pickle with another #V).
// Throws IOError (unreadable/corrupt), SecurityError (forbidden global), InvalidInputError
// (a key missing or of the wrong shape, naming the key with the expected and actual shape).
HandModel load_mano_pickle(const std::string& path, const LoadOptions& options = {});
// Same from an already parsed pickle; doc.source() names the file (and gives the side).
HandModel mano_from_pickle(const pickle::Document& doc, const LoadOptions& options = {});

// Writes a MANO-structured Python 2 protocol-2 pickle (keys v_template, shapedirs (chumpy
// Select over a Ch of #V x 3 x #S), posedirs, J_regressor (scipy csc_matrix), J (recomputed
// as J_regressor * v_template), weights, kintree_table (int64, root 2^32-1), f (uint32),
// hands_components / hands_mean (when present), bs_type, bs_style). Not written: MANO's
// hands_coeffs (not kept in HandModel), vertex_regions and anchors (no MANO key; use
// .oakhand). A model loaded with LeftShapedirs::Smplx gets the file's sign back.
// \pre validate(model) passes.
void save_mano_pickle(const HandModel& model, const std::string& path);
std::string mano_pickle_bytes(const HandModel& model);

// Writes / reads the .oakhand format described above (round trip is bit-exact).
void save_model(const HandModel& model, const std::string& path);
HandModel load_oakhand(const std::string& path, const LoadOptions& options = {});
// Same from memory; `source` names it in messages. options.side / tip_vertex_ids, when set,
// override the header; left_shapedirs does not apply (the header records the values' convention).
HandModel oakhand_from_bytes(const std::vector<uint8_t>& data, const std::string& source,
                             const LoadOptions& options = {});
std::vector<uint8_t> oakhand_bytes(const HandModel& model);

// One OakInk grasp (MANO parameters in the object's canonical frame) is a HandParams of
// params_json.hpp: pose 48 axis-angle, root first (radians), shape #S (10 in OakInk), tsl (m).

// Reads a released hand_param.pkl (keys pose, shape, tsl; any array shape with 48 / #S / 3
// values; other keys ignored). Throws IOError / SecurityError / InvalidInputError.
HandParams read_hand_params(const std::string& path);
HandParams hand_params_from_pickle(const pickle::Document& doc);
// Writes hand_param.pkl as Python 3 numpy would (protocol 3, dict of float32 or float64
// arrays of shape (48,), (#S,), (3,)).
void write_hand_params(const std::string& path, const HandParams& params, bool float32 = true);

// What a hand file holds, for `oakink hand info`.
struct HandFileEntry {
  std::string key;             // top-level key (dict key or .oakhand array name)
  std::string type;            // "ndarray", "chumpy Select", "chumpy Ch", "scipy csc_matrix", "str", ...
  std::string dtype;           // numpy dtype ("<f8", ">f8", "|u1"), empty for non-arrays
  std::vector<int64_t> shape;  // array / matrix shape, empty for non-arrays
  std::string value;           // short value for scalars and strings (e.g. "lrotmin")
};
struct HandFileInfo {
  std::string path;
  std::string format;          // "mano-pickle", "oakhand", "hand-params", "pickle"
  int pickle_protocol = -1;    // -1 when not a pickle; 0 = no PROTO opcode (protocol 0/1)
  std::vector<std::string> globals;  // allowed globals the pickle references
  std::vector<HandFileEntry> entries;
  bool loads = false;          // loads as a hand model / hand params without error
  std::string error;           // why not (the exception message), empty when it loads
  // Hand models only (when loads is true):
  std::optional<Side> side;
  std::string side_source;     // "file name", "header", "assumed (file name says neither)"
  std::string left_shapedirs;  // left models: the convention their shapedirs were read in ("manotorch" | "smplx")
  std::array<int, 5> tip_vertex_ids{};
  int num_vertices = 0, num_faces = 0, num_joints = 0, num_shape = 0, num_pose_components = 0;
};

// Describes a file (any of the formats above) without throwing for content problems, which
// go to `error`; throws IOError only when the file cannot be read at all.
HandFileInfo describe_hand_file(const std::string& path);
nlohmann::json to_json(const HandFileInfo& info);

}  // namespace oakink::hand
