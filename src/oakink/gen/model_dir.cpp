#include "oakink/gen/model_dir.hpp"

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/core/npy.hpp"

namespace oakink::gen {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr const char* kFormat = "oakink-gen-model";
constexpr const char* kSplitLaw = "md5(object id) mod 10: 0-7 train, 8 val, 9 test";

std::string lower_name(Variant v) {
  switch (v) {
    case Variant::GraspGen: return "graspgen";
    case Variant::IntGen: return "intgen";
    case Variant::HoverGen: return "hovergen";
  }
  return "?";
}

Json terms_json(const LossTerms& t) {
  return {{"kl", t.kl},         {"h2o", t.h2o},     {"o2h", t.o2h}, {"vertex", t.vertex},
          {"edge", t.edge},     {"total", t.total}, {"h2h", t.h2h}};
}
LossTerms terms_from(const Json& j) {
  LossTerms t;
  t.kl = j.at("kl");
  t.h2o = j.at("h2o");
  t.o2h = j.at("o2h");
  t.vertex = j.at("vertex");
  t.edge = j.at("edge");
  t.total = j.at("total");
  t.h2h = j.value("h2h", 0.0);  // HoverGen's; absent in models written before it
  return t;
}

std::string hex64(std::uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

Json info_json(const ModelInfo& i) {
  Json sig = Json::object();
  if (!i.trainer_signature.empty()) sig = Json::parse(i.trainer_signature);
  return {{"format", kFormat},
          {"version", kModelFormatVersion},
          {"task", lower_name(i.variant)},
          {"intents", i.variant == Variant::IntGen ? Json(i.num_intents) : Json(nullptr)},
          {"intent_names", {"use", "hold", "lift-up", "hand-out"}},
          {"refine_iterations", i.refine_iterations},
          {"hand_model", {{"name", i.hand_model}, {"vertices", i.hand_vertices}}},
          {"translation_convention", convention_name(i.convention)},
          {"bps", {{"file", "bps_basis.npy"}, {"fingerprint", hex64(i.basis_fingerprint)}}},
          {"train_points", i.train_points},
          {"data",
           {{"repository", i.repository},
            {"category", i.category},
            {"split_law", kSplitLaw},
            {"train", {{"digest", i.train_digest}, {"grasps", i.train_grasps}, {"objects", i.train_objects}}},
            {"val", {{"digest", i.val_digest}, {"grasps", i.val_grasps}, {"objects", i.val_objects}}}}},
          {"training", {{"epochs", i.epochs}, {"steps", i.steps}, {"seed", i.seed}, {"signature", sig}}},
          {"val_losses", i.has_val ? Json{{"coarse", terms_json(i.coarse_val)}, {"refine", terms_json(i.refine_val)}}
                                   : Json(nullptr)},
          {"files", {{"coarsenet", "coarsenet.pt"}, {"refinenet", "refinenet.pt"}, {"basis", "bps_basis.npy"}}},
          {"imported", i.imported_coarse.empty() ? Json(nullptr)
                                                 : Json{{"coarsenet", i.imported_coarse},
                                                        {"refinenet", i.imported_refine},
                                                        {"bps", i.imported_bps.empty() ? Json(nullptr) : Json(i.imported_bps)}}},
          {"created", i.created}};
}

ModelInfo info_from(const Json& j) {
  ModelInfo i;
  i.variant = parse_variant(j.at("task").get<std::string>());
  i.num_intents = j.at("intents").is_null() ? 0 : j.at("intents").get<int>();
  i.refine_iterations = j.at("refine_iterations");
  i.hand_model = j.at("hand_model").at("name");
  i.hand_vertices = j.at("hand_model").at("vertices");
  const std::string conv = j.at("translation_convention");
  if (conv != "oakink" && conv != "grabnet") throw IOError("translation_convention '" + conv + "' is not oakink or grabnet");
  i.convention = conv == "oakink" ? TranslConvention::OakInk : TranslConvention::GrabNet;
  i.basis_fingerprint = std::stoull(j.at("bps").at("fingerprint").get<std::string>(), nullptr, 16);
  i.train_points = j.at("train_points");
  const Json& d = j.at("data");
  i.repository = d.at("repository");
  i.category = d.at("category");
  i.train_digest = d.at("train").at("digest");
  i.train_grasps = d.at("train").at("grasps");
  i.train_objects = d.at("train").at("objects");
  i.val_digest = d.at("val").at("digest");
  i.val_grasps = d.at("val").at("grasps");
  i.val_objects = d.at("val").at("objects");
  const Json& t = j.at("training");
  i.epochs = t.at("epochs");
  i.steps = t.at("steps");
  i.seed = t.at("seed");
  i.trainer_signature = t.at("signature").dump();
  if (!j.at("val_losses").is_null()) {
    i.has_val = true;
    i.coarse_val = terms_from(j.at("val_losses").at("coarse"));
    i.refine_val = terms_from(j.at("val_losses").at("refine"));
  }
  i.created = j.value("created", "");
  if (j.contains("imported") && j.at("imported").is_object()) {
    const Json& m = j.at("imported");
    i.imported_coarse = m.at("coarsenet");
    i.imported_refine = m.at("refinenet");
    if (!m.at("bps").is_null()) i.imported_bps = m.at("bps");
  }
  return i;
}

CoarseNetConfig coarse_config(const ModelInfo& i, int threads) {
  return CoarseNetConfig{i.variant, i.variant == Variant::IntGen ? i.num_intents : 2, threads};
}
RefineNetConfig refine_config(const ModelInfo& i, int threads) {
  return RefineNetConfig{i.variant == Variant::HoverGen ? Variant::HoverGen : Variant::GraspGen, i.refine_iterations,
                         threads, i.hand_vertices};
}

}  // namespace

ModelInfo import_model(const std::string& dir, const hand::HandModel& hand, const ImportOptions& o) {
  require(o.refine_iterations >= 1, "import_model: RefineNet needs at least one iteration");
  require(o.variant != Variant::IntGen || o.num_intents >= 1, "import_model: IntGen needs at least one intent");
  ModelInfo info;
  info.variant = o.variant;
  info.num_intents = o.variant == Variant::IntGen ? o.num_intents : 0;
  info.refine_iterations = o.refine_iterations;
  info.hand_model = hand.name;
  info.hand_vertices = hand.num_vertices();
  info.convention = o.convention;
  const geom::MatX3d basis = o.bps_path.empty() ? default_bps_basis() : load_bps_basis(o.bps_path);
  info.basis_fingerprint = bps_fingerprint(basis);
  info.imported_coarse = fs::absolute(o.coarse_path).lexically_normal().string();
  info.imported_refine = fs::absolute(o.refine_path).lexically_normal().string();
  if (!o.bps_path.empty()) info.imported_bps = fs::absolute(o.bps_path).lexically_normal().string();
  const CoarseNet coarse = CoarseNet::load(o.coarse_path, coarse_config(info, 1));
  const StateDict refine_dict = read_state_dict(o.refine_path);
  // RefineNet reads one distance per hand vertex: its bn1 says how many the file was trained with.
  if (const auto it = refine_dict.find("bn1.weight"); it != refine_dict.end() && it->second.numel() != hand.num_vertices())
    throw InvalidInputError(o.refine_path + ": this RefineNet reads " + std::to_string(it->second.numel()) +
                            " hand-to-object distances (bn1), the hand model '" + hand.name + "' has " +
                            std::to_string(hand.num_vertices()) + " vertices; pass the hand it was trained with (" +
                            (it->second.numel() == kHandVertices ? "MANO_RIGHT.pkl for 778" : "the same model") + ")");
  RefineNet refine(refine_config(info, 1));
  refine.load_state_dict(refine_dict, o.refine_path);
  save_model(dir, coarse, refine, info, basis);
  return read_model_info(dir);
}

Variant parse_variant(const std::string& name) {
  if (name == "graspgen") return Variant::GraspGen;
  if (name == "intgen") return Variant::IntGen;
  if (name == "hovergen") return Variant::HoverGen;
  throw InvalidInputError("task '" + name + "' is not one of graspgen, intgen, hovergen");
}

std::string ModelInfo::summary() const {
  std::ostringstream s;
  s << lower_name(variant) << " on " << (category.empty() ? "all categories" : category) << " (hand model '" << hand_model << "', "
    << hand_vertices << " vertices): " << train_grasps << " train / " << val_grasps << " val grasps, " << epochs
    << " epochs";
  if (has_val) s << ", val loss coarse " << coarse_val.total << " refine " << refine_val.total;
  return s.str();
}

void save_model(const std::string& dir, const CoarseNet& coarse, const RefineNet& refine, const ModelInfo& info,
                const geom::MatX3d& basis) {
  const std::string W = "save_model(" + dir + "): ";
  if (coarse.config().variant != info.variant)
    throw InvalidInputError(W + "CoarseNet is " + variant_name(coarse.config().variant) + ", the info says " +
                            variant_name(info.variant));
  if (info.variant == Variant::IntGen && coarse.config().num_intents != info.num_intents)
    throw InvalidInputError(W + "CoarseNet has " + std::to_string(coarse.config().num_intents) + " intents, the info " +
                            std::to_string(info.num_intents));
  if (refine.config().hand_vertices != info.hand_vertices || refine.config().iterations != info.refine_iterations)
    throw InvalidInputError(W + "RefineNet reads " + std::to_string(refine.config().hand_vertices) + " vertices over " +
                            std::to_string(refine.config().iterations) + " iterations, the info says " +
                            std::to_string(info.hand_vertices) + " and " + std::to_string(info.refine_iterations));
  if (basis.rows() != kBpsSize || bps_fingerprint(basis) != info.basis_fingerprint)
    throw InvalidInputError(W + "the basis is not the one the info names (fingerprint " + hex64(info.basis_fingerprint) + ")");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IOError(dir + ": cannot create the model folder: " + ec.message());
  write_state_dict(coarse.state_dict(), (fs::path(dir) / "coarsenet.pt").string(), coarse.state_dict_keys());
  write_state_dict(refine.state_dict(), (fs::path(dir) / "refinenet.pt").string(), refine.state_dict_keys());
  std::vector<double> b(std::size_t(basis.rows()) * 3);
  for (Eigen::Index r = 0; r < basis.rows(); ++r)
    for (int c = 0; c < 3; ++c) b[std::size_t(r) * 3 + std::size_t(c)] = basis(r, c);
  write_npy((fs::path(dir) / "bps_basis.npy").string(), {basis.rows(), 3}, b);
  ModelInfo i = info;
  if (i.created.empty()) i.created = utc_now();
  // model.json last: a folder with a model.json is complete.
  write_file_atomic((fs::path(dir) / "model.json").string(), info_json(i).dump(2) + "\n");
}

ModelInfo read_model_info(const std::string& dir) {
  const fs::path p = fs::path(dir) / "model.json";
  if (!fs::exists(p))
    throw IOError(dir + ": not a generator model folder (no model.json; `oakink gen train` writes one)");
  const std::string text = read_file(p.string());
  Json j;
  try {
    j = Json::parse(text);
  } catch (const std::exception& e) {
    throw IOError(p.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", "") != kFormat)
    throw IOError(p.string() + ": not an oakink generator model (format is not '" + kFormat + "')");
  const int version = j.value("version", 0);
  if (version > kModelFormatVersion)
    throw IOError(p.string() + ": model format version " + std::to_string(version) + " is newer than this oakink reads (" +
                  std::to_string(kModelFormatVersion) + "); update oakink");
  try {
    return info_from(j);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw IOError(p.string() + ": a field is missing or has the wrong type (" + e.what() + ")");
  }
}

GenModel load_model(const std::string& dir, const hand::HandModel& hand, std::optional<Variant> expected, int threads) {
  const ModelInfo info = read_model_info(dir);
  if (expected && *expected != info.variant)
    throw InvalidInputError(dir + ": the model is " + lower_name(info.variant) + ", not " + lower_name(*expected) +
                            " (train one with `oakink gen train --variant " + lower_name(*expected) + "`)");
  if (hand.name != info.hand_model || hand.num_vertices() != info.hand_vertices)
    throw InvalidInputError(dir + ": the model was trained with the hand model '" + info.hand_model + "' (" +
                            std::to_string(info.hand_vertices) + " vertices), not '" + hand.name + "' (" +
                            std::to_string(hand.num_vertices()) + "); give the hand it was trained with (`--hand`; for left hands keep the right-hand model and sample with `--side left`)");
  const fs::path d(dir);
  const NpyArray b = read_npy((d / "bps_basis.npy").string());
  require_shape(b, {kBpsSize, 3}, (d / "bps_basis.npy").string());
  geom::MatX3d basis(kBpsSize, 3);
  for (int r = 0; r < kBpsSize; ++r)
    for (int c = 0; c < 3; ++c) basis(r, c) = b.values[std::size_t(r) * 3 + std::size_t(c)];
  if (bps_fingerprint(basis) != info.basis_fingerprint)
    throw IOError((d / "bps_basis.npy").string() + ": the basis' fingerprint " + hex64(bps_fingerprint(basis)) +
                  " is not the " + hex64(info.basis_fingerprint) + " of model.json (the file was replaced?)");
  CoarseNet coarse(coarse_config(info, threads));
  coarse.load_state_dict(read_state_dict((d / "coarsenet.pt").string()), (d / "coarsenet.pt").string());
  RefineNet refine(refine_config(info, threads));
  refine.load_state_dict(read_state_dict((d / "refinenet.pt").string()), (d / "refinenet.pt").string());
  return GenModel{dir, info, std::move(coarse), std::move(refine), std::move(basis)};
}

}  // namespace oakink::gen
