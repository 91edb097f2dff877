#include "io/joint_file.hpp"

#include <fstream>

#include <gtest/gtest.h>

#include "io/vrml.hpp"
#include "io_test_util.hpp"

namespace simhuman::io {
namespace {

using test::data_path;
using test::has_warning;
using test::TempDir;

std::vector<JointDef> parse(const std::string& text, std::vector<std::string>* warnings = nullptr) {
  return parse_joint_file(text, "j.dat", nullptr, warnings);
}

TEST(JointFile, ParsesDissertationSample) {
  std::string text = read_text_file(data_path("man.dat"));
  std::string mesh;
  std::vector<std::string> warnings;
  auto joints = parse_joint_file(text, "man.dat", &mesh, &warnings);
  EXPECT_EQ(mesh, "man.wrl");
  ASSERT_EQ(joints.size(), 7u);
  const char* names[] = {"Hip", "Abdomen", "Chest", "Right_Thigh", "Right_Shin", "Left_Thigh", "Left_Shin"};
  const int parents[] = {-1, 0, 1, 0, 3, 0, 5};
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(joints[i].name, names[i]);
    EXPECT_EQ(joints[i].parent, parents[i]) << names[i];
    EXPECT_EQ(joints[i].mesh, -1);
  }
  EXPECT_EQ(joints[0].centre, glm::vec3(0, 0.4f, 0));
  EXPECT_EQ(joints[1].min, glm::vec3(-1.45f, -0.6f, -0.5f));
  EXPECT_EQ(joints[1].max, glm::vec3(0.45f, 0.6f, 0.5f));
  EXPECT_EQ(joints[3].centre, glm::vec3(-0.036f, 0.35f, 0.01f));
  EXPECT_EQ(joints[6].centre, glm::vec3(0.037f, 0.2f, 0.01f));
  // The sample's "END Adbomen" closes Abdomen, with a warning pointing at line 15.
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(has_warning(warnings, "man.dat:15:5: warning", "END name 'Adbomen' does not match NODE 'Abdomen'"));
}

TEST(JointFile, LoadBodyLinksMeshesByName) {
  std::vector<std::string> warnings;
  BodyModel m = load_body(data_path("man.dat"), &warnings);
  EXPECT_EQ(m.name, "man");
  EXPECT_EQ(m.mesh_file, "man.wrl");
  ASSERT_EQ(m.meshes.size(), 7u);
  ASSERT_EQ(m.joints.size(), 7u);
  for (const JointDef& j : m.joints) {
    ASSERT_GE(j.mesh, 0);
    EXPECT_EQ(m.meshes[static_cast<std::size_t>(j.mesh)].name, j.name);
  }
  EXPECT_EQ(m.find_joint("Left_Shin"), 6);
  EXPECT_EQ(m.joints[6].parent, m.find_joint("Left_Thigh"));
  EXPECT_TRUE(has_warning(warnings, "Adbomen"));
}

TEST(JointFile, FreeLayoutCommentsCenterSpellingAndBareEnd) {
  auto joints = parse(
      "# a comment line\nMESH  body files/my body.wrl   # trailing comment\n"
      "  NODE Root   # the root\n    max 1 2 3\n    center 0.5 0 0\n"
      "    NODE Kid\n    END\n    min -1 -2 -3\n  END Root\n"
      "NODE Second\nEND\n");
  ASSERT_EQ(joints.size(), 3u);
  EXPECT_EQ(joints[0].centre, glm::vec3(0.5f, 0, 0));
  EXPECT_EQ(joints[0].min, glm::vec3(-1, -2, -3));  // attributes may follow the children
  EXPECT_EQ(joints[0].max, glm::vec3(1, 2, 3));
  EXPECT_EQ(joints[1].parent, 0);
  EXPECT_EQ(joints[1].centre, glm::vec3(0));  // missing attributes are zero
  EXPECT_EQ(joints[2].parent, -1);            // a second root
  std::string mesh;
  parse_joint_file("MESH  body files/my body.wrl   # c\nNODE a\nEND", "j.dat", &mesh);
  EXPECT_EQ(mesh, "body files/my body.wrl");
}

TEST(JointFile, WriterRoundTrip) {
  BodyModel m = load_body(data_path("man.dat"));
  std::string text = to_joint_file(m);
  EXPECT_EQ(text.rfind("MESH man.wrl\nNODE Hip\n  centre 0 0.4 0\n  min 0 0 0\n  max 0 0 0\n  NODE Abdomen\n", 0), 0u)
      << text;
  EXPECT_NE(text.find("  END Abdomen\n"), std::string::npos);
  EXPECT_NE(text.find("    centre 0.037 0.2 0.01\n"), std::string::npos);
  std::vector<std::string> warnings;
  std::string mesh;
  auto joints = parse_joint_file(text, "copy.dat", &mesh, &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(mesh, "man.wrl");
  ASSERT_EQ(joints.size(), m.joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    joints[i].mesh = m.joints[i].mesh;
    EXPECT_EQ(joints[i], m.joints[i]);
  }
}

TEST(JointFile, WriterOrdersChildrenUnderParents) {
  // Children listed before their parent still come out nested correctly.
  BodyModel m;
  m.mesh_file = "x.wrl";
  for (const char* n : {"Kid", "Root", "Grandkid"}) {
    Mesh mesh;
    mesh.name = n;
    m.meshes.push_back(mesh);
    JointDef j;
    j.name = n;
    j.mesh = static_cast<int>(m.meshes.size()) - 1;
    m.joints.push_back(j);
  }
  m.joints[0].parent = 1;
  m.joints[2].parent = 0;
  auto joints = parse(to_joint_file(m));
  ASSERT_EQ(joints.size(), 3u);
  EXPECT_EQ(joints[0].name, "Root");
  EXPECT_EQ(joints[1].name, "Kid");
  EXPECT_EQ(joints[1].parent, 0);
  EXPECT_EQ(joints[2].name, "Grandkid");
  EXPECT_EQ(joints[2].parent, 1);
}

TEST(JointFile, SaveAndLoadBodyRoundTrip) {
  TempDir dir;
  BodyModel m = load_body(data_path("man.dat"));
  m.joints[2].min = {-0.123456789f, -1e-7f, -3.14159274f};
  m.joints[2].max = {0.5f, 1e-7f, 3.14159274f};
  save_body(m, dir / "copy.dat");
  EXPECT_TRUE(std::filesystem::exists(dir / "man.wrl"));
  BodyModel back = load_body(dir / "copy.dat");
  EXPECT_EQ(back, m);
  // Without a mesh_file the VRML file is named after the .dat, and a model
  // without a name is named after the .dat too.
  m.mesh_file.clear();
  m.name.clear();
  save_body(m, dir / "second.dat");
  back = load_body(dir / "second.dat");
  EXPECT_EQ(back.mesh_file, "second.wrl");
  EXPECT_EQ(back.name, "second");
  EXPECT_EQ(back.meshes, m.meshes);
  EXPECT_EQ(back.joints, m.joints);
}

TEST(JointFile, WriterRejectsModelsTheFormatCannotHold) {
  BodyModel m = load_body(data_path("man.dat"));
  auto throws = [&](auto change) {
    BodyModel c = m;
    change(c);
    EXPECT_THROW(to_joint_file(c), std::invalid_argument);
  };
  throws([](BodyModel& c) { c.joints[1].name = "two words"; });
  throws([](BodyModel& c) { c.joints[1].name = c.joints[2].name; });
  throws([](BodyModel& c) { c.joints[1].mesh = 2; });
  throws([](BodyModel& c) { c.joints[1].mesh = -1; });
  throws([](BodyModel& c) { c.joints[1].parent = 1; });
  throws([](BodyModel& c) { c.joints[1].parent = 99; });
  throws([](BodyModel& c) {  // a cycle: 1 -> 2 -> 1
    c.joints[1].parent = 2;
    c.joints[2].parent = 1;
  });
  throws([](BodyModel& c) { c.mesh_file = "a\nb.wrl"; });
  throws([](BodyModel& c) { c.mesh_file = "x #y.wrl"; });
}

TEST(JointFile, WriteJointFileIsAtomicReplace) {
  TempDir dir;
  BodyModel m = load_body(data_path("man.dat"));
  write_joint_file(m, dir / "a.dat");
  m.joints.pop_back();
  write_joint_file(m, dir / "a.dat");
  auto joints = parse_joint_file(read_text_file(dir / "a.dat"), "a.dat");
  EXPECT_EQ(joints.size(), 6u);
}

// ---------------------------------------------------------------------------
// Bad input

TEST(JointFileErrors, MissingMesh) {
  EXPECT_PARSE_ERROR(parse("\nNODE Hip\nEND"), "j.dat", 2,
                     "expected 'MESH' followed by the path of the VRML file, found 'NODE'");
  EXPECT_PARSE_ERROR(parse("MESH\nNODE Hip\nEND"), "j.dat", 1,
                     "expected the path of the VRML file after MESH, found end of line");
  EXPECT_PARSE_ERROR(parse(""), "j.dat", 1, "expected 'MESH'");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\n"), "j.dat", 2, "expected at least one NODE, found end of file");
}

TEST(JointFileErrors, BadNumbers) {
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\ncentre 0 abc 0\nEND"), "j.dat", 3,
                     "j.dat:3:10: expected a number after 'centre', found 'abc'");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nmin 0 nan 0\nEND"), "j.dat", 3,
                     "expected a finite number after 'min', found 'nan' (NaN and infinity are not allowed)");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nmax inf 0 0\nEND"), "j.dat", 3,
                     "expected a finite number after 'max', found 'inf'");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nmax 1e40 0 0\nEND"), "j.dat", 3,
                     "within float range after 'max', found '1e40'");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\ncentre 0 0.4\nEND"), "j.dat", 3,
                     "expected a number after 'centre' (x y z), found end of line");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\ncentre 0 0.4 0 5\nEND"), "j.dat", 3,
                     "expected end of line after the 3 numbers of 'centre', found '5'");
}

TEST(JointFileErrors, StructureErrors) {
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nNODE Hip\nEND\nEND"), "j.dat", 3,
                     "expected a unique NODE name, found a second 'Hip' (first at line 2)");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\ncentre 0 0 0\n"), "j.dat", 4,
                     "expected END for NODE 'Hip' opened at line 2, found end of file");
  EXPECT_PARSE_ERROR(
      parse("MESH a.wrl\nNODE Hip\nNODE Abdomen\nEND Hip\n"), "j.dat", 4,
      "expected END Abdomen to close NODE 'Abdomen' opened at line 3, found END Hip (is an END missing?)");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nEND\nEND\n"), "j.dat", 4, "END without an open NODE");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE\nEND\n"), "j.dat", 2,
                     "expected a joint name after NODE, found end of line");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Left Thigh\nEND\n"), "j.dat", 2,
                     "expected end of line after 'NODE Left', found 'Thigh'");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nrotation 0 0 0\nEND\n"), "j.dat", 3,
                     "expected NODE, END, centre, min or max, found 'rotation'");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\ncentre 0 0 0\n"), "j.dat", 2, "expected NODE before 'centre'");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\ncentre 0 0 0\ncentre 1 1 1\nEND\n"), "j.dat", 4,
                     "expected one 'centre' line in NODE 'Hip', found a second one");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nMESH b.wrl\nNODE a\nEND"), "j.dat", 2,
                     "expected NODE, found a second MESH line");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE a\nEND\nbogus"), "j.dat", 4, "expected NODE, found 'bogus'");
}

TEST(JointFileErrors, MinGreaterThanMax) {
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nmin 0 0.5 0\nmax 0 0.2 0\nEND"), "j.dat", 4,
                     "expected min <= max about axis y in NODE 'Hip', found min 0.5 > max 0.2");
  EXPECT_PARSE_ERROR(parse("MESH a.wrl\nNODE Hip\nmin 0 0 0.5\nEND"), "j.dat", 3, "about axis z");
}

TEST(JointFileErrors, NestingIsCapped) {
  std::string text = "MESH a.wrl\n";
  for (int i = 0; i < 300; ++i) text += "NODE n" + std::to_string(i) + "\n";
  EXPECT_PARSE_ERROR(parse(text), "j.dat", 258, "nested at most 256 deep");
}

TEST(JointFileErrors, LoadBodyNeedsAMeshPerNode) {
  TempDir dir;
  std::filesystem::copy_file(data_path("man.wrl"), dir / "man.wrl");
  std::ofstream(dir / "bad.dat") << "MESH man.wrl\nNODE Hip\n  NODE Tail\n  END Tail\nEND Hip\n";
  std::string file = display_name(dir / "bad.dat");
  EXPECT_PARSE_ERROR(load_body(dir / "bad.dat"), file, 3, "expected a mesh named 'Tail' in ");
  std::ofstream(dir / "nowrl.dat") << "MESH missing.wrl\nNODE Hip\nEND\n";
  file = display_name(dir / "nowrl.dat");
  EXPECT_PARSE_ERROR(load_body(dir / "nowrl.dat"), file, 1,
                     "expected a readable VRML file after MESH, found 'missing.wrl'");
  // Errors inside the VRML file name the VRML file.
  std::ofstream(dir / "broken.wrl") << "#VRML V2.0 utf8\nShape {\n";
  std::ofstream(dir / "broken.dat") << "MESH broken.wrl\nNODE Hip\nEND\n";
  EXPECT_PARSE_ERROR(load_body(dir / "broken.dat"), display_name(dir / "broken.wrl"), 3, "expected '}'");
  EXPECT_THROW(load_body(dir / "none.dat"), FileError);
}

}  // namespace
}  // namespace simhuman::io
