#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "robot/robot_description.hpp"
#include "robot/mesh_loader.hpp"
#include "test_support.hpp"

using rhomp::InputError;
using namespace rhomp::robot;

namespace {

std::string linkXml(const std::string& name, const std::string& body = "") {
  return "<link name=\"" + name + "\">" + body + "</link>";
}
std::string jointXml(const std::string& name, const std::string& type, const std::string& parent, const std::string& child,
                  const std::string& extra = "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/>" + extra + "</joint>";
}
std::string robotXml(const std::string& body) { return "<robot name=\"test\">" + body + "</robot>"; }

/// The message of the InputError that reading `xml` throws ("" if it does not throw).
std::string readError(const std::string& xml) {
  try {
    readUrdfString(xml, "test.urdf");
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST(UrdfReader, ReadsTheHumanoid) {
  const RobotDescription d = readUrdfFile(rhomp::test::humanoidUrdf());
  EXPECT_EQ(d.name, "rhomp_humanoid");
  EXPECT_EQ(d.links.front().name, "base_link");
  int movable = 0;
  for (const JointDescription& j : d.joints) movable += j.type != JointType::Fixed;
  EXPECT_GE(movable, 21);
  EXPECT_TRUE(d.warnings.empty());
  const LinkDescription& upper_arm = d.links[d.findLink("l_upper_arm_link")];
  ASSERT_EQ(upper_arm.collisions.size(), 1u);
  EXPECT_EQ(upper_arm.collisions[0].shape.kind, Shape::Kind::Capsule);
  EXPECT_DOUBLE_EQ(upper_arm.collisions[0].shape.radius, 0.045);
  EXPECT_DOUBLE_EQ(upper_arm.collisions[0].shape.length, 0.22);
}

TEST(UrdfReader, MissingFileNamesThePath) {
  try {
    readUrdfFile("/nonexistent/robot.urdf");
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/robot.urdf: URDF file not found"), std::string::npos);
  }
}

TEST(UrdfReader, MalformedXmlGivesTheLine) {
  const std::string message = readError("<robot name=\"x\">\n<link name=\"a\">\n</robot>");
  EXPECT_NE(message.find("test.urdf:"), std::string::npos) << message;
  EXPECT_NE(message.find("malformed XML"), std::string::npos) << message;
}

TEST(UrdfReader, RejectsNonRobotRoot) {
  EXPECT_NE(readError("<sdf/>").find("root element must be <robot>"), std::string::npos);
}

TEST(UrdfReader, UrdfdomRejectionBecomesOneMessage) {
  const std::string message = readError(robotXml(linkXml("a") + jointXml("j", "revolute", "a", "missing_link")));
  EXPECT_NE(message.find("invalid URDF"), std::string::npos) << message;
}

TEST(UrdfReader, RejectsFloatingAndPlanarJointsByName) {
  EXPECT_NE(readError(robotXml(linkXml("a") + linkXml("b") + jointXml("free_base", "floating", "a", "b", ""))).find("'free_base'"),
            std::string::npos);
  const std::string planar = readError(robotXml(linkXml("a") + linkXml("b") + jointXml("glide", "planar", "a", "b", "<axis xyz=\"0 0 1\"/>")));
  EXPECT_NE(planar.find("joint 'glide': type 'planar' is not supported"), std::string::npos) << planar;
}

TEST(UrdfReader, RejectsBadMimics) {
  const std::string unknown = readError(robotXml(linkXml("a") + linkXml("b") +
                                               jointXml("j", "revolute", "a", "b",
                                                     "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" "
                                                     "velocity=\"1\"/><mimic joint=\"ghost\"/>")));
  EXPECT_NE(unknown.find("joint 'j': <mimic> refers to unknown joint 'ghost'"), std::string::npos) << unknown;
  const std::string mimic_a = "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/><mimic joint=\"jb\"/>";
  const std::string mimic_b = "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/><mimic joint=\"ja\"/>";
  const std::string cycle = readError(robotXml(linkXml("a") + linkXml("b") + linkXml("c") + jointXml("ja", "revolute", "a", "b", mimic_a) +
                                            jointXml("jb", "revolute", "b", "c", mimic_b)));
  EXPECT_NE(cycle.find("cycle"), std::string::npos) << cycle;
}

TEST(UrdfReader, RejectsZeroAxisAndInvertedLimits) {
  EXPECT_NE(readError(robotXml(linkXml("a") + linkXml("b") +
                            jointXml("j", "revolute", "a", "b",
                                  "<axis xyz=\"0 0 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>")))
                .find("joint 'j': <axis> must be a finite, non-zero vector"),
            std::string::npos);
  EXPECT_NE(readError(robotXml(linkXml("a") + linkXml("b") +
                            jointXml("j", "revolute", "a", "b",
                                  "<axis xyz=\"0 0 1\"/><limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/>")))
                .find("joint 'j': lower limit"),
            std::string::npos);
}

TEST(UrdfReader, CapsuleExtensionAndItsErrors) {
  const RobotDescription d = readUrdfString(
      robotXml(linkXml("a", "<collision><geometry><capsule radius=\"0.1\" length=\"0.3\"/></geometry></collision>"
                      "<collision><geometry><sphere radius=\"0.2\"/></geometry></collision>")),
      "test.urdf");
  ASSERT_EQ(d.links[0].collisions.size(), 2u);
  EXPECT_EQ(d.links[0].collisions[0].shape.kind, Shape::Kind::Capsule);
  EXPECT_EQ(d.links[0].collisions[1].shape.kind, Shape::Kind::Sphere);
  const std::string bad =
      readError(robotXml(linkXml("a", "<collision><geometry><capsule radius=\"-1\" length=\"0.3\"/></geometry></collision>")));
  EXPECT_NE(bad.find("link 'a'"), std::string::npos) << bad;
  EXPECT_NE(bad.find("'radius' must be a positive number, got '-1'"), std::string::npos) << bad;
}

TEST(UrdfReader, UnresolvedMeshesWarnOnceAndNameTheLinksLeftWithoutGeometry) {
  const std::string mesh = "<geometry><mesh filename=\"package://nowhere/meshes/part.stl\"/></geometry>";
  const RobotDescription d = readUrdfString(
      robotXml(linkXml("a", "<visual>" + mesh + "</visual><collision>" + mesh + "</collision>") +
            linkXml("b", "<visual>" + mesh + "</visual><collision><geometry><box size=\"1 1 1\"/></geometry></collision>") +
            jointXml("j", "fixed", "a", "b", "")),
      "test.urdf");
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_NE(d.warnings[0].find("3 mesh file(s) not found"), std::string::npos) << d.warnings[0];
  EXPECT_NE(d.warnings[0].find("package://nowhere/meshes/part.stl"), std::string::npos);
  EXPECT_NE(d.warnings[1].find("link 'a' has no collision geometry left"), std::string::npos) << d.warnings[1];
  EXPECT_TRUE(d.links[0].collisions.empty());
  EXPECT_EQ(d.links[1].collisions.size(), 1u);
}

TEST(UrdfReader, ResolvesPackagePathsFromTheUrdfLocation) {
  // <tmp>/my_robot/urdf/r.urdf refers to package://my_robot/meshes/m.stl
  const rhomp::test::TempFile urdf("r.urdf", "");
  const std::filesystem::path package = std::filesystem::path(urdf.dir()) / "my_robot";
  std::filesystem::create_directories(package / "urdf");
  std::filesystem::create_directories(package / "meshes");
  std::ofstream(package / "meshes" / "m.stl") << "solid m\nendsolid m\n";
  const std::string xml =
      robotXml(linkXml("a", "<collision><geometry><mesh filename=\"package://my_robot/meshes/m.stl\"/></geometry></collision>"));
  std::ofstream((package / "urdf" / "r.urdf").string()) << xml;
  const RobotDescription d = readUrdfFile((package / "urdf" / "r.urdf").string());
  ASSERT_EQ(d.links[0].collisions.size(), 1u);
  EXPECT_EQ(d.links[0].collisions[0].shape.kind, Shape::Kind::Mesh);
  EXPECT_EQ(d.links[0].collisions[0].shape.mesh_file, (package / "meshes" / "m.stl").string());
  EXPECT_TRUE(d.warnings.empty());
}

TEST(UrdfReader, ResolvesPackagesSideBySideThroughAmentAndThroughGivenRoots) {
  const rhomp::test::TempFile root("x", "");
  const std::filesystem::path dir(root.dir());
  auto writeMesh = [](const std::filesystem::path& file) {
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file) << "solid m\nendsolid m\n";
  };
  auto meshOf = [](const std::string& package, const std::string& urdf_dir, const UrdfReadOptions& options = {}) {
    const std::string xml = robotXml(linkXml(
        "a", "<collision><geometry><mesh filename=\"package://" + package + "/meshes/m.stl\"/></geometry></collision>"));
    const RobotDescription d = readUrdfString(xml, "r.urdf", urdf_dir, options);
    return d.links[0].collisions.empty() ? std::string() : d.links[0].collisions[0].shape.mesh_file;
  };
  // <ws>/robot_bringup/urdf/r.urdf refers to package://robot_meshes: a sibling package.
  writeMesh(dir / "ws" / "robot_meshes" / "meshes" / "m.stl");
  std::filesystem::create_directories(dir / "ws" / "robot_bringup" / "urdf");
  EXPECT_EQ(meshOf("robot_meshes", (dir / "ws" / "robot_bringup" / "urdf").string()),
            (dir / "ws" / "robot_meshes" / "meshes" / "m.stl").string());
  // ROS 2 install space: <prefix>/share/<package>.
  writeMesh(dir / "install" / "share" / "ament_pkg" / "meshes" / "m.stl");
  ::setenv("AMENT_PREFIX_PATH", ("/nonexistent:" + (dir / "install").string()).c_str(), 1);
  EXPECT_EQ(meshOf("ament_pkg", "/"), (dir / "install" / "share" / "ament_pkg" / "meshes" / "m.stl").string());
  ::unsetenv("AMENT_PREFIX_PATH");
  EXPECT_EQ(meshOf("ament_pkg", "/"), "");
  // A given root that holds the package, or is the package.
  writeMesh(dir / "elsewhere" / "given_pkg" / "meshes" / "m.stl");
  UrdfReadOptions options;
  options.package_paths = {(dir / "elsewhere").string()};
  EXPECT_EQ(meshOf("given_pkg", "/", options), (dir / "elsewhere" / "given_pkg" / "meshes" / "m.stl").string());
  options.package_paths = {(dir / "elsewhere" / "given_pkg").string()};
  EXPECT_EQ(meshOf("given_pkg", "/", options), (dir / "elsewhere" / "given_pkg" / "meshes" / "m.stl").string());
  // "package:///name/..." (Talos' URDF writes an extra slash) names the same package.
  EXPECT_EQ(meshOf("/given_pkg", "/", options), (dir / "elsewhere" / "given_pkg" / "meshes" / "m.stl").string());
}

TEST(UrdfReader, ANegativeMeshScaleMirrorsTheMesh) {
  // As in Talos' URDF, one mesh file serves the left and the right part: scale="1 -1 1".
  const rhomp::test::TempFile mesh("tetra.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  auto linkWithScale = [&](const std::string& scale) {
    return robotXml(linkXml("a", "<collision><geometry><mesh filename=\"" + mesh.path() + "\" scale=\"" + scale +
                                     "\"/></geometry></collision>"));
  };
  const RobotDescription d = readUrdfString(linkWithScale("1 -1 1"), "r.urdf");
  ASSERT_EQ(d.links[0].collisions.size(), 1u);
  EXPECT_EQ(d.links[0].collisions[0].shape.mesh_scale, Eigen::Vector3d(1, -1, 1));
  const rhomp::robot::TriangleMesh mirrored = rhomp::robot::loadTriangleMesh(mesh.path(), Eigen::Vector3d(1, -1, 1));
  const rhomp::robot::TriangleMesh original = rhomp::robot::loadTriangleMesh(mesh.path(), Eigen::Vector3d::Ones());
  // The same signed volume (sum of det[a b c] / 6 over the triangles): the triangles stay outward.
  auto volume = [](const rhomp::robot::TriangleMesh& m) {
    double v = 0.0;
    for (const Eigen::Vector3i& t : m.triangles) v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
    return v;
  };
  EXPECT_NEAR(volume(mirrored), volume(original), 1e-12);
  EXPECT_GT(std::abs(volume(original)), 0.1);
  for (const Eigen::Vector3d& v : mirrored.vertices) EXPECT_LE(v.y(), 0.0);
  try {
    readUrdfString(linkWithScale("1 0 1"), "r.urdf");
    ADD_FAILURE() << "a zero scale was accepted";
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("mesh scale must be finite and non-zero"), std::string::npos);
  }
}

TEST(UrdfReader, AnUndeclaredWorldParentIsTheWorldFrame) {
  // As in Simbody's Atlas example: a fixed joint from 'world' places the root link.
  const RobotDescription d = readUrdfString(
      robotXml(linkXml("pelvis") + linkXml("arm") + jointXml("arm_joint", "revolute", "pelvis", "arm") +
               "<joint name=\"attach\" type=\"fixed\"><origin xyz=\"0 0 0.5\"/><parent link=\"world\"/>"
               "<child link=\"pelvis\"/></joint>"),
      "atlas.urdf");
  ASSERT_EQ(d.notes.size(), 1u);
  EXPECT_NE(d.notes[0].find("atlas.urdf: parent link 'world' is not declared; it is taken as the world frame"),
            std::string::npos);
  ASSERT_EQ(d.links.size(), 3u);
  EXPECT_EQ(d.links[0].name, "world");
  const rhomp::robot::RobotModel robot(d);
  ASSERT_EQ(robot.dof(), 1);
  rhomp::robot::KinematicsData data = robot.createData();
  robot.calcKinematics(data, Eigen::VectorXd::Zero(1));
  EXPECT_NEAR(robot.linkPose(data, robot.linkIndex("pelvis")).translation().z(), 0.5, 1e-12);
  // A declared 'world' link stays an ordinary link, without a note.
  EXPECT_TRUE(readUrdfString(robotXml(linkXml("world") + linkXml("b") + jointXml("j", "fixed", "world", "b", "")), "w.urdf")
                  .notes.empty());
}

TEST(UrdfReader, LinksWithoutInertialHaveZeroMass) {
  const RobotDescription d = readUrdfString(robotXml(linkXml("a")), "test.urdf");
  EXPECT_FALSE(d.links[0].has_inertial);
  EXPECT_EQ(d.links[0].mass, 0.0);
}

TEST(UrdfReader, JointsFollowDocumentOrderDepthFirst) {
  // urdfdom keeps children in name order; rhomp keeps the document's order.
  const RobotDescription d = readUrdfString(
      robotXml(linkXml("root") + linkXml("z_child") + linkXml("a_child") + linkXml("z_grandchild") +
            jointXml("z_joint", "revolute", "root", "z_child") + jointXml("a_joint", "revolute", "root", "a_child") +
            jointXml("z_grand_joint", "continuous", "z_child", "z_grandchild", "<axis xyz=\"1 0 0\"/>")),
      "test.urdf");
  ASSERT_EQ(d.joints.size(), 3u);
  EXPECT_EQ(d.joints[0].name, "z_joint");
  EXPECT_EQ(d.joints[1].name, "z_grand_joint");
  EXPECT_EQ(d.joints[2].name, "a_joint");
  EXPECT_TRUE(std::isinf(d.joints[1].lower) && d.joints[1].lower < 0);
  EXPECT_TRUE(std::isinf(d.joints[1].upper) && d.joints[1].upper > 0);
  for (std::size_t l = 1; l < d.links.size(); ++l)
    EXPECT_LT(d.joints[d.links[l].parent_joint].parent_link, static_cast<int>(l)) << "parent before child";
}

TEST(UrdfReader, RejectsLoopsAndSecondParentsNamingTheJoint) {
  const std::string loop = readError(robotXml(linkXml("r") + linkXml("b") + linkXml("c") + jointXml("rb", "revolute", "r", "b") +
                                              jointXml("bc", "revolute", "b", "c") + jointXml("cb", "revolute", "c", "b")));
  EXPECT_NE(loop.find("kinematic loop or a second parent"), std::string::npos) << loop;
  const std::string two_parents = readError(robotXml(linkXml("r") + linkXml("a") + linkXml("b") + jointXml("ra", "revolute", "r", "a") +
                                                     jointXml("rb", "revolute", "r", "b") + jointXml("ab", "revolute", "a", "b")));
  EXPECT_NE(two_parents.find("link 'b': reached a second time"), std::string::npos) << two_parents;
}

/// A chain of `links` links joined by fixed joints.
std::string chainXml(int links) {
  std::string body = linkXml("l0");
  body.reserve(static_cast<std::size_t>(links) * 110);
  for (int i = 1; i < links; ++i) {
    body += linkXml("l" + std::to_string(i));
    body += jointXml("j" + std::to_string(i), "fixed", "l" + std::to_string(i - 1), "l" + std::to_string(i), "");
  }
  return robotXml(body);
}

TEST(UrdfReader, LongChainsDoNotOverflowTheStack) {
  EXPECT_EQ(readUrdfString(chainXml(static_cast<int>(kMaxUrdfLinks)), "chain.urdf").links.size(), kMaxUrdfLinks);
}

TEST(UrdfReader, AbsurdSizesAreOneErrorBeforeParsing) {
  // One link too many, and a chain of 10^6 (130 MB of XML; refused by counting, not parsing).
  EXPECT_NE(readError(chainXml(static_cast<int>(kMaxUrdfLinks) + 1)).find("1001 <link> elements; rhomp reads robots of up to 1000 links"),
            std::string::npos);
  const std::string million = readError(chainXml(1000000));
  EXPECT_NE(million.find("test.urdf: 1000000 <link> elements"), std::string::npos) << million;
  // A 1 GB file (sparse: no disk used) is refused by its size.
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "rhomp-test-1gb.urdf";
  std::filesystem::remove(path);
  { std::ofstream(path).put('<'); }
  std::filesystem::resize_file(path, std::uintmax_t{1} << 30);
  std::string message;
  try {
    readUrdfFile(path.string());
  } catch (const InputError& error) {
    message = error.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(message.find("rhomp-test-1gb.urdf: the URDF file is 1024 MB; rhomp reads input files of up to 64 MB"), std::string::npos)
      << message;
}

TEST(UrdfReader, ElementsUrdfdomDropsAreErrors) {
  // urdfdom keeps the link but loses a <collision> without <geometry> (and the ones after it).
  const std::string message = readError(robotXml(
      linkXml("a", "<collision></collision><collision><geometry><box size=\"1 1 1\"/></geometry></collision>")));
  EXPECT_NE(message.find("invalid URDF"), std::string::npos) << message;
}

TEST(UrdfReader, RejectsMimicOfAFixedJointAndAbsurdNumbers) {
  const std::string mimic = readError(robotXml(
      linkXml("a") + linkXml("b") + linkXml("c") + jointXml("weld", "fixed", "a", "b", "") +
      jointXml("m", "revolute", "b", "c",
               "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/><mimic joint=\"weld\"/>")));
  EXPECT_NE(mimic.find("<mimic> refers to fixed joint 'weld'"), std::string::npos) << mimic;
  EXPECT_NE(readError(robotXml(linkXml("a", "<inertial><mass value=\"1e300\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" "
                                            "ixz=\"0\" iyz=\"0\"/></inertial>")))
                .find("link 'a': <inertial> needs"),
            std::string::npos);
  EXPECT_NE(readError(robotXml(linkXml("a") + linkXml("b") +
                               jointXml("j", "revolute", "a", "b",
                                        "<origin xyz=\"1e300 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" "
                                        "effort=\"1\" velocity=\"1\"/>")))
                .find("joint 'j': <origin> must be finite"),
            std::string::npos);
  // A huge but finite axis is scaled, not rejected.
  const RobotDescription d = readUrdfString(
      robotXml(linkXml("a") + linkXml("b") +
               jointXml("j", "revolute", "a", "b", "<axis xyz=\"1e200 1e200 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>")),
      "test.urdf");
  EXPECT_TRUE(d.joints[0].axis.isApprox(Eigen::Vector3d(1, 1, 0).normalized()));
}
