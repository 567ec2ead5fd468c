#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "testing/testing.hpp"

using namespace oakink::geom;

namespace {

// Unit cube [0,1]^3, 8 vertices, 12 outward triangles.
Mesh unit_cube() {
  Mesh m;
  m.V.resize(8, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 0, 3, 2,  // z = 0
      4, 5, 6, 4, 6, 7,     // z = 1
      0, 1, 5, 0, 5, 4,     // y = 0
      3, 7, 6, 3, 6, 2,     // y = 1
      0, 4, 7, 0, 7, 3,     // x = 0
      1, 2, 6, 1, 6, 5;     // x = 1
  return m;
}

Mesh decorated_cube() {
  Mesh m = unit_cube();
  m.V.array() = m.V.array() * 0.1 + 0.0123456789;  // non-representable decimals
  compute_normals(m);
  m.colors.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.colors.row(i) << i / 7.0, 1.0 - i / 7.0, 0.5;
  m.labels = {0, 1, 2, 3, 4, 5, 6, -7};
  return m;
}

// Expects an IOError whose message contains every fragment.
template <class F>
void expect_io_error(F&& f, std::initializer_list<const char*> fragments) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const oakink::IOError& e) {
    for (const char* frag : fragments) EXPECT_NE(std::string(e.what()).find(frag), std::string::npos) << e.what() << "  [missing: " << frag << "]";
  }
}

const char* kCubeObj =
    "# cube with texture seams and assorted records\r\n"
    "mtllib missing_file.mtl\r\n"
    "o cube\r\n"
    "v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\n"
    "v\t0  0   1\r\nv 1 0 1 1.0\r\nv 1 1 1\r\nv 0 1 1\r\n"
    "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\n"
    "vn 0 0 -1\r\n"
    "g bottom\r\nusemtl red\r\ns off\r\n"
    "f 1/1 3/2 2/3\r\n"
    "f 1//1 4//1 3//1\r\n"
    "f 5/1/1 6/2/1 7/3/1 8/1/1   # quad, fan-triangulated\r\n"
    "f -8 -7 -3 -4\r\n"    // y = 0 quad with relative indices: 1 2 6 5
    "f 4 8 7 3\r\n"
    "f 1 5 8 4\r\n"
    "f 2 3 7 6\r\n";

}  // namespace

TEST(MeshIO, ObjHandlesRealWorldRecords) {
  Mesh m = parse_obj(kCubeObj, "cube.obj");
  EXPECT_EQ(m.num_vertices(), 8);
  EXPECT_EQ(m.num_faces(), 12);
  EXPECT_EQ(m.N.rows(), 0);  // not every corner names a normal
  EXPECT_TRUE(m.colors.size() == 0);
  EXPECT_EQ(m.F.row(2), Vec3i(4, 5, 6).transpose());  // quad 5 6 7 8, fan from its first corner
  EXPECT_EQ(m.F.row(3), Vec3i(4, 6, 7).transpose());
  EXPECT_EQ(m.F.row(4), Vec3i(0, 1, 5).transpose());  // relative -8 -7 -3 -4 = 1 2 6 5
  EXPECT_EQ(m.F.row(5), Vec3i(0, 5, 4).transpose());
  // Orientation of the first face as written (1 3 2 is outward for z = 0).
  EXPECT_NEAR(signed_volume(m), 1.0, 1e-12);
  EXPECT_TRUE(check_topology(m).watertight);
}

TEST(MeshIO, ObjNormalsAndColors) {
  const std::string text =
      "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 0 0 1 0.5 0.5 0.5\n"
      "vn 0 0 -2\nvn 1 1 1\n"
      "f 1//1 3//1 2//1\nf 1//1 2//1 4//1\nf 2//2 3//2 4//2\nf 1//1 4//1 3//1\n";
  Mesh m = parse_obj(text, "t.obj");
  ASSERT_EQ(m.N.rows(), 4);
  EXPECT_NEAR(m.N(0, 2), -1.0, 1e-12);  // normalized
  // vertex 2 (index 1) is referenced with vn 1 and vn 2: averaged, unit length
  EXPECT_NEAR(m.N.row(1).norm(), 1.0, 1e-12);
  EXPECT_GT(m.N(1, 0), 0.0);
  ASSERT_EQ(m.colors.rows(), 4);
  EXPECT_DOUBLE_EQ(m.colors(3, 1), 0.5);
  // 0..255 colors are recognised by a component above 1.
  Mesh b = parse_obj("v 0 0 0 255 0 51\nv 1 0 0 0 0 0\nv 0 1 0 0 0 0\nf 1 2 3\n", "b.obj");
  EXPECT_DOUBLE_EQ(b.colors(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(b.colors(0, 2), 0.2);
  ReadOptions no_normals;
  no_normals.read_normals = false;
  EXPECT_EQ(parse_obj(text, "t.obj", no_normals).N.rows(), 0);
}

TEST(MeshIO, ObjWeldMergesSeams) {
  // Two triangles of a square, each with its own copy of the shared diagonal.
  const std::string text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 4 5 6\n";
  EXPECT_EQ(check_topology(parse_obj(text, "s.obj")).boundary_edges, 6);
  ReadOptions weld;
  weld.weld = true;
  Mesh m = parse_obj(text, "s.obj", weld);
  EXPECT_EQ(m.num_vertices(), 4);
  TopologyReport r = check_topology(m);
  EXPECT_EQ(r.boundary_edges, 4);
  EXPECT_EQ(r.components, 1);
}

TEST(MeshIO, ObjErrorsNameFileLineAndProblem) {
  const std::string vs = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_io_error([&] { parse_obj(vs + "f 1 2 4\n", "bad.obj"); }, {"bad.obj", "line 4", "out of range"});
  expect_io_error([&] { parse_obj(vs + "f 0 1 2\n", "bad.obj"); }, {"line 4", "index 0"});
  expect_io_error([&] { parse_obj(vs + "f -1 -2 -4\n", "bad.obj"); }, {"line 4", "relative"});
  expect_io_error([&] { parse_obj("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "bad.obj"); }, {"line 2", "non-finite"});
  expect_io_error([&] { parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 inf\nf 1 2 3\n", "bad.obj"); }, {"line 3", "non-finite"});
  expect_io_error([&] { parse_obj("v 0 0 0\nv 1 0.5.3 0\nv 0 1 0\nf 1 2 3\n", "bad.obj"); }, {"line 2", "malformed number"});
  expect_io_error([&] { parse_obj("v 0 0\n", "bad.obj"); }, {"line 1", "2 values"});
  expect_io_error([&] { parse_obj(vs + "f 1 2\n", "bad.obj"); }, {"line 4", "corners"});
  expect_io_error([&] { parse_obj(vs + "f 1 2 3x\n", "bad.obj"); }, {"line 4", "malformed"});
  expect_io_error([&] { parse_obj(vs + "f 1//9 2//9 3//9\n", "bad.obj"); }, {"line 4", "normal index 9"});
  expect_io_error([&] { parse_obj(vs, "empty.obj"); }, {"empty.obj", "no faces"});
  expect_io_error([&] { parse_obj(vs + std::string("\x01\x02garbage\n"), "bin.obj"); }, {"line 4", "unexpected text"});
  expect_io_error([&] { parse_obj(vs + "1.5 2 3\n", "stray.obj"); }, {"line 4", "unexpected text '1.5'"});
  EXPECT_EQ(parse_obj("\xEF\xBB\xBF" + vs + "f 1 2 3\n", "bom.obj").num_faces(), 1);
  // A forward reference is resolved against the final vertex count.
  EXPECT_EQ(parse_obj("v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n", "fwd.obj").num_faces(), 1);
  expect_io_error([] { read_mesh("/nonexistent/dir/mesh.obj"); }, {"/nonexistent/dir/mesh.obj", "does not exist"});
  expect_io_error([] { read_mesh("mesh.stl"); }, {"mesh.stl", "extension"});
}

TEST(MeshIO, RoundTripObj) {
  const std::string dir = oakink::testing::temp_dir();
  Mesh m = decorated_cube();
  write_mesh(dir + "/c.OBJ", m);
  Mesh r = read_mesh(dir + "/c.OBJ");
  EXPECT_EQ(r.V, m.V);  // shortest round-trip decimal: exact
  EXPECT_EQ(r.F, m.F);
  ASSERT_EQ(r.N.rows(), 8);
  EXPECT_LT((r.N - m.N).cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_EQ(r.colors.rows(), 8);
  EXPECT_LT((r.colors - m.colors).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(r.labels.empty());  // OBJ has no labels
}

TEST(MeshIO, RoundTripPlyAsciiAndBinary) {
  const std::string dir = oakink::testing::temp_dir();
  Mesh m = decorated_cube();
  for (PlyFormat format : {PlyFormat::Ascii, PlyFormat::BinaryLittleEndian}) {
    const std::string path = dir + (format == PlyFormat::Ascii ? "/a.ply" : "/b.ply");
    write_ply(path, m, format);
    Mesh r = read_mesh(path);
    EXPECT_EQ(r.V, m.V);
    EXPECT_EQ(r.F, m.F);
    ASSERT_EQ(r.N.rows(), 8);
    EXPECT_LT((r.N - m.N).cwiseAbs().maxCoeff(), 1e-6);  // float normals
    ASSERT_EQ(r.colors.rows(), 8);
    EXPECT_LE((r.colors - m.colors).cwiseAbs().maxCoeff(), 0.5 / 255 + 1e-12);  // uchar colors
    EXPECT_EQ(r.labels, m.labels);
  }
  // A bare mesh writes and reads back bare.
  Mesh bare = unit_cube();
  write_mesh(dir + "/bare.ply", bare);
  Mesh r = read_mesh(dir + "/bare.ply");
  EXPECT_EQ(r.V, bare.V);
  EXPECT_EQ(r.N.rows(), 0);
  EXPECT_EQ(r.colors.rows(), 0);
  EXPECT_TRUE(r.labels.empty());
}

namespace {
template <class T>
void put(std::string& s, T v, bool big = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  if (big) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}
}  // namespace

TEST(MeshIO, PlyAnyScalarTypesAndSkipsUnknown) {
  // Binary: short coordinates, ushort colors, uchar label, extra elements/properties
  // (scalar and list) before and after, a quad with uint count and ushort indices.
  for (bool big : {false, true}) {
    std::string s = "ply\r\nformat ";
    s += big ? "binary_big_endian" : "binary_little_endian";
    s += " 1.0\r\ncomment made by hand\nobj_info test\n"
         "element camera 1\nproperty float32 fx\nproperty list uint8 int16 junk\n"
         "element vertex 4\nproperty int16 x\nproperty double confidence\nproperty int16 y\nproperty int16 z\n"
         "property uint16 red\nproperty uint16 green\nproperty uint16 blue\nproperty uint8 alpha\nproperty uchar label\n"
         "element face 1\nproperty list uint32 uint16 vertex_index\nproperty list uchar float texcoord\n"
         "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\r\n";
    put<float>(s, 500.f, big);
    put<std::uint8_t>(s, 2);
    put<std::int16_t>(s, 7, big);
    put<std::int16_t>(s, -7, big);
    const std::int16_t xyz[4][3] = {{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0}};
    for (int i = 0; i < 4; ++i) {
      put<std::int16_t>(s, xyz[i][0], big);
      put<double>(s, 0.25, big);
      put<std::int16_t>(s, xyz[i][1], big);
      put<std::int16_t>(s, xyz[i][2], big);
      put<std::uint16_t>(s, 65535, big);
      put<std::uint16_t>(s, 0, big);
      put<std::uint16_t>(s, std::uint16_t(13107 * i), big);
      put<std::uint8_t>(s, 255);
      put<std::uint8_t>(s, std::uint8_t(10 + i));
    }
    put<std::uint32_t>(s, 4, big);
    for (std::uint16_t v : {0, 1, 2, 3}) put<std::uint16_t>(s, v, big);
    put<std::uint8_t>(s, 2);
    put<float>(s, 0.5f, big);
    put<float>(s, 0.5f, big);
    put<std::int32_t>(s, 0, big);
    put<std::int32_t>(s, 1, big);
    Mesh m = parse_ply(s, big ? "be.ply" : "le.ply");
    ASSERT_EQ(m.num_vertices(), 4);
    ASSERT_EQ(m.num_faces(), 2);
    EXPECT_EQ(m.V.row(2), Eigen::RowVector3d(2, 3, 0));
    EXPECT_EQ(m.F.row(1), Vec3i(0, 2, 3).transpose());
    EXPECT_DOUBLE_EQ(m.colors(1, 0), 1.0);
    EXPECT_DOUBLE_EQ(m.colors(3, 2), 0.6);
    EXPECT_EQ(m.labels, (std::vector<int>{10, 11, 12, 13}));
    EXPECT_NEAR(surface_area(m), 6.0, 1e-12);
  }
  // ASCII with float colors, extra whitespace and an unknown trailing element.
  const std::string a =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nproperty float r\nproperty float g\nproperty float b\n"
      "element face 1\nproperty list uchar int vertex_indices\nelement extra 2\nproperty list int int stuff\nend_header\n"
      "0 0 0  0 0 1  0.25 0.5 1\n1 0 0\t0 0 1 0 0 0\n\n0 1 0 0 0 1 1 1 1\n3 0 1 2\n0\n2 5 6\n";
  Mesh m = parse_ply(a, "a.ply");
  EXPECT_EQ(m.num_faces(), 1);
  ASSERT_EQ(m.N.rows(), 3);
  EXPECT_DOUBLE_EQ(m.N(2, 2), 1.0);
  EXPECT_DOUBLE_EQ(m.colors(0, 1), 0.5);
  EXPECT_TRUE(m.labels.empty());
}

TEST(MeshIO, PlyErrorsNameFileLocationAndProblem) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(parse_ply(head + body, "ok.ply").num_faces(), 1);
  expect_io_error([&] { parse_ply(head + "0 0 0\n1 0 0\n", "short.ply"); }, {"short.ply", "line 12", "truncated"});
  expect_io_error([&] { parse_ply(head + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "n.ply"); }, {"line 11", "vertex 1", "non-finite"});
  expect_io_error([&] { parse_ply(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "r.ply"); }, {"line 13", "face 0", "out of range"});
  expect_io_error([&] { parse_ply(head + "0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n", "x.ply"); }, {"line 11", "4 values"});
  expect_io_error([&] { parse_ply(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n", "x.ply"); }, {"line 13", "integer"});
  expect_io_error([&] { parse_ply(head + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "x.ply"); }, {"line 11", "malformed number 'zero'"});
  expect_io_error([&] { parse_ply("plx\n" + head.substr(4) + body, "h.ply"); }, {"h.ply", "header line 1", "not a PLY"});
  expect_io_error([&] { parse_ply("ply\nformat ascii 1.0\nelement vertex 3\nproperty flaot x\nend_header\n", "h.ply"); },
                  {"header line 4", "unknown property type 'flaot'"});
  expect_io_error([&] { parse_ply("ply\nformat ascii 1.0\nfoo bar\nend_header\n", "h.ply"); }, {"header line 3", "unexpected"});
  expect_io_error([&] { parse_ply("ply\nformat ascii 1.0\nelement vertex 3\n", "h.ply"); }, {"end_header"});
  expect_io_error([&] { parse_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n", "pc.ply"); },
                  {"pc.ply", "no faces"});
  expect_io_error([&] { parse_ply("ply\nformat binary_middle_endian 1.0\nend_header\n", "h.ply"); }, {"header line 2", "unknown format"});

  // Binary: body shorter than declared names the element index.
  std::string bin = format_ply(unit_cube(), PlyFormat::BinaryLittleEndian);
  const std::size_t body_start = bin.find("end_header\n") + 11;
  expect_io_error([&] { parse_ply(bin.substr(0, body_start + 5 * 24 + 10), "t.ply"); }, {"t.ply", "vertex 5", "truncated"});
  expect_io_error([&] { parse_ply(bin.substr(0, bin.size() - 3), "t.ply"); }, {"t.ply", "face 11", "truncated"});
  std::string bad_index = bin;
  std::int32_t nine = 9;
  std::memcpy(&bad_index[body_start + 8 * 24 + 13 * 3 + 1], &nine, 4);  // face 3, first index
  expect_io_error([&] { parse_ply(bad_index, "t.ply"); }, {"face 3", "vertex index 9", "out of range"});
  std::string nan_coord = bin;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(&nan_coord[body_start + 2 * 24 + 8], &nan, 8);
  expect_io_error([&] { parse_ply(nan_coord, "t.ply"); }, {"vertex 2", "non-finite"});
}

TEST(MeshIO, FuzzedFilesParseOrThrowNeverCrash) {
  Mesh m = decorated_cube();
  const std::string inputs[] = {format_obj(m), format_ply(m, PlyFormat::Ascii), format_ply(m, PlyFormat::BinaryLittleEndian),
                                std::string(kCubeObj)};
  std::mt19937 rng(1234);
  int parsed = 0, rejected = 0;
  for (int which = 0; which < 4; ++which) {
    const std::string& original = inputs[which];
    for (int trial = 0; trial < 400; ++trial) {
      std::string s = original;
      const int mode = trial % 3;
      if (mode == 0) {
        s.resize(std::uniform_int_distribution<std::size_t>(0, s.size())(rng));
      } else {
        const int flips = 1 + int(rng() % 4);
        for (int k = 0; k < flips; ++k) {
          std::size_t at = std::uniform_int_distribution<std::size_t>(0, s.size() - 1)(rng);
          s[at] = mode == 1 ? char(rng() & 0xff) : "0123456789 -+.e/\n#fvn"[rng() % 21];
        }
      }
      try {
        Mesh r = which % 3 == 0 ? parse_obj(s, "fuzz.obj") : parse_ply(s, "fuzz.ply");
        validate(r, "fuzzed mesh");  // whatever parses is a valid mesh
        EXPECT_GT(r.num_faces(), 0);
        check_topology(r);
        ++parsed;
      } catch (const oakink::Error&) {
        ++rejected;
      }
    }
  }
  EXPECT_GT(parsed, 100);
  EXPECT_GT(rejected, 100);
}

TEST(MeshIO, YcbScansLoad) {
  const char* files[] = {"003_cracker_box.obj", "005_tomato_soup_can.obj", "006_mustard_bottle.obj", "011_banana.obj",
                         "035_power_drill.obj"};
  for (const char* file : files) {
    OAKINK_REQUIRE_YCB(path, file);
    SCOPED_TRACE(file);
    Mesh raw = read_mesh(path);
    EXPECT_GT(raw.num_vertices(), 7800);
    EXPECT_LT(raw.num_vertices(), 7900);
    EXPECT_EQ(raw.num_faces(), 15728);
    EXPECT_EQ(raw.N.rows(), raw.num_vertices());
    const Vec3 size = bounding_box(raw).extent();
    EXPECT_GT(size.maxCoeff(), 0.05);  // metres: hand-held objects, 5 cm .. 40 cm
    EXPECT_LT(size.maxCoeff(), 0.40);
    ReadOptions weld;
    weld.weld = true;
    Mesh welded = read_mesh(path, weld);
    // These Blender exports share `v` records across texture seams (the seams split `vt`
    // only), so welding finds little or nothing to merge; it must never add vertices.
    EXPECT_LE(welded.num_vertices(), raw.num_vertices());
    EXPECT_GT(welded.num_faces(), 15000);
    TopologyReport before = check_topology(raw), after = check_topology(welded);
    EXPECT_LE(after.boundary_edges, before.boundary_edges);
    EXPECT_LE(after.components, before.components);
    EXPECT_GE(before.components, 1);
    if (before.watertight && before.manifold) {  // every edge shared by exactly two faces
      EXPECT_EQ(2 * before.edges, 3 * before.faces);
    }
    if (before.outward) {
      EXPECT_GT(signed_volume(raw), 0.0);
    }
    // The file's normals (vn indices differ from v indices in some scans) agree with the
    // geometry's area-weighted vertex normals.
    const MatX3d geometric = vertex_normals(raw);
    EXPECT_GT((raw.N.array() * geometric.array()).rowwise().sum().mean(), 0.9);
    std::cout << file << " area " << surface_area(raw) << " m^2, volume " << signed_volume(raw) * 1e6 << " cm^3, size "
              << size.transpose() << " m\n";
    std::cout << file << " raw:    " << before.summary() << "\n" << file << " welded: " << after.summary() << "\n";
  }
}

TEST(MeshIO, YcbBananaParsesToItsKnownSize) {
  OAKINK_REQUIRE_YCB(path, "011_banana.obj");
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  auto t0 = std::chrono::steady_clock::now();
  Mesh m = parse_obj(text, path);
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  t0 = std::chrono::steady_clock::now();
  Mesh from_file = read_mesh(path);
  double file_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "011_banana.obj (" << text.size() << " bytes): parse_obj " << ms << " ms, read_mesh " << file_ms << " ms\n";
  EXPECT_EQ(from_file.V, m.V);
  EXPECT_EQ(m.num_vertices(), 7866);
  EXPECT_EQ(m.num_faces(), 15728);
  const double length = bounding_box(m).extent().maxCoeff();
  EXPECT_GT(length, 0.15);
  EXPECT_LT(length, 0.25);
}

// Inputs found by fuzzing (scripts/fuzz.sh; fixtures/fuzz/), each once a crash or undefined
// behaviour: they must read, or be refused with an oakink::Error.
TEST(MeshIO, FuzzFindingsReadOrAreRefused) {
  const std::string dir = oakink::testing::source_dir() + "/tests/geom/fixtures/fuzz";
  // weld_vertices converted a cell index of 5.6e30 / 1e-9 to long (UBSan: outside the range).
  const std::string text = oakink::testing::read_text(dir + "/weld-huge-coordinate.obj");
  ASSERT_FALSE(text.empty());
  oakink::geom::ReadOptions weld;
  weld.weld = true;
  const oakink::geom::Mesh m = oakink::geom::parse_obj(text, "weld-huge-coordinate.obj", weld);
  EXPECT_GT(m.num_vertices(), 0);
  EXPECT_GT(m.num_faces(), 0);
  // Far vertices stay apart, near ones still weld.
  oakink::geom::Mesh far;
  far.V.resize(4, 3);
  far.V << 5.5e30, 0, 0, 5.5e30, 0, 0, -5.5e30, 0, 0, 1e-3, 0, 0;
  far.F.resize(1, 3);
  far.F << 0, 2, 3;
  EXPECT_EQ(oakink::geom::weld_vertices(far, 1e-9), 1);
  EXPECT_EQ(far.num_vertices(), 3);
}
