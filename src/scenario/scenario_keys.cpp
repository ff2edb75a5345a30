#include "scenario/scenario_keys.hpp"

#include <cctype>
#include <stdexcept>

namespace rhomp::scenario {

namespace {

const std::vector<KeySection> kSections = {
    {"(top level)",
     "a scenario file",
     {
         {"name", "string", "a folder under results/: not empty, not absolute, no ..", "scenario", "",
          "results go to results/<name> by default"},
         {"include", "file", "", "none", "",
          "this file is laid over that one: maps merge key by key, anything else replaces; a robot with another urdf replaces "
          "the included robot section whole; paths inside an included file are relative to that file"},
         {"robot", "map", "", "required", "", "the robot (robot)"},
         {"scene", "file", "", "none", "", "environment objects, a scene file (scene file)"},
         {"objects", "list", "", "none", "", "more objects, in the scene file's format (objects[])"},
         {"human_hand", "map", "", "none", "", "the disturber, a sphere tracked by the Kalman filter (human_hand)"},
         {"collision", "map", "", "defaults below", "", "the collision cost (collision)"},
         {"graspables", "list", "", "none", "", "the grasp heuristic of the kinematic simulation (graspables[])"},
         {"target", "map", "", "none", "", "where an object is to be put, for place_error_m (target)"},
         {"parameters", "map", "", "defaults below", "", "timing, integrator, RMRC, neurons, risk, plant (parameters)"},
         {"mps", "list", "", "required", "", "linear-attractor MPs on task maps (mps[])"},
         {"replace_mps", "list", "", "none", "",
          "MPs that take the place of the (included) MPs of the same name, in the mps[] format"},
         {"skills", "list", "", "required", "", "CTRNNs, one neuron per child, eq. 4-10 (skills[])"},
         {"root", "name", "a skill", "the first skill", "", "the root skill"},
         {"reactions", "names", "skills", "none", "", "skills reported as reactions"},
         {"optimizer", "map", "", "defaults below", "", "the horizon problem of eq. 11 (optimizer)"},
     }},
    {"robot",
     "the robot",
     {
         {"urdf", "file", "", "required", "", "the URDF (relative to the file that names it)"},
         {"base", "pose", "{position, rpy}", "the world origin", "m, rad", "where the URDF's root link is (robot.base)"},
         {"initial", "map", "joint name -> value within its limits", "0 clipped to the limits", "rad or m", "the start configuration"},
         {"package_paths", "files", "", "none", "",
          "folders searched first for package://NAME/ meshes (each holds NAME/ or is NAME); then --package-path, "
          "ROS_PACKAGE_PATH, AMENT_PREFIX_PATH/share, the URDF's folder and its parents"},
         {"frames", "map", "name -> link, or name -> {link, point, rpy}", "none", "",
          "names a behaviour file uses wherever a link is expected: a link under another name, or a frame fixed to a link "
          "(robot.frames.NAME); a task point, grasp point or similarity point is then given in this frame, an orientation "
          "goal is this frame's, a gaze axis is in its axes"},
         {"joint_groups", "map", "name -> [joints]", "none", "",
          "names wherever a list of joints (or one name) is; [] for parts a robot lacks (a joints MP on it has no dimension)"},
         {"poses", "map", "name -> {joint: value}", "none", "rad or m",
          "named joint values; a joints MP's goal may name one (it must give every joint of the MP)"},
     }},
    {"robot.frames.NAME",
     "a frame fixed to a link (the map form of a robot.frames entry)",
     {
         {"link", "name", "a link", "required", "", "the link the frame is fixed to"},
         {"point", "[x, y, z]", "", "[0, 0, 0]", "m", "its origin in the link"},
         {"rpy", "[x, y, z]", "", "[0, 0, 0]", "rad", "its axes in the link (roll, pitch, yaw)"},
     }},
    {"robot.base",
     "a pose",
     {
         {"position", "[x, y, z]", "", "required", "m", "the origin"},
         {"rpy", "[x, y, z]", "", "[0, 0, 0]", "rad", "roll, pitch, yaw"},
     }},
    {"human_hand",
     "the disturber: its true path, what the tracker gets of it, and what its risk protects",
     {
         {"name", "string", "", "human_hand", "", "the environment object that shows the hand"},
         {"radius", "number", "> 0", "0.05", "m", "the hand sphere's radius"},
         {"waypoints", "list", "times increasing", "waypoints or csv required", "",
          "true path, linear between waypoints (human_hand.waypoints[])"},
         {"csv", "file", "rows t,x,y,z", "waypoints or csv required", "s, m",
          "or the tracked samples themselves (NaN rows are dropouts)"},
         {"noise", "number", ">= 0", "0", "m", "tracking noise added to the waypoints"},
         {"dropouts", "list", "[start, end] pairs, end after start", "none", "s", "intervals without samples"},
         {"seed", "integer", "", "1", "", "of the tracking noise"},
         {"risk_objects", "names", "objects", "every graspable", "", "the objects the risk of eq. 12 protects"},
     }},
    {"human_hand.waypoints[]",
     "a point of the hand's true path",
     {
         {"t", "number", ">= 0, increasing", "required", "s", "time"},
         {"position", "[x, y, z]", "", "required", "m", "where the hand is"},
     }},
    {"collision",
     "the collision cost (robot/collision_model.hpp)",
     {
         {"enabled", "bool", "", "true", "",
          "false: no pairs, no collision avoidance (a robot without any collision shape is an error unless this says false)"},
         {"meshes", "string", "convex_hull or exact", "convex_hull", "",
          "mesh shapes: their convex hull (Qhull; GJK, fast) or exact (triangle BVH)"},
         {"hull_tolerance", "number", ">= 0", "0.001", "m",
          "hull points less than this outside are left out and the hull is grown by how far they lie outside "
          "(conservative); 0: the full hull"},
         {"margin", "number", "> 0", "0.05", "m",
          "d_l: pairs farther apart cost nothing; self pairs that no configuration in the joint ranges brings this close are "
          "left out"},
         {"slope", "number", ">= 0", "1.0", "", "s of the cost"},
         {"weight", "number", ">= 0", "1.0", "", "w of the cost"},
         {"touching_distance", "number", ">= 0", "0.001", "m", "self pairs closer than this at the initial pose are left out"},
         {"smoothing", "number", ">= 0", "0", "m",
          "r > 0: boxes, cylinders and capsules rounded into strictly convex bodies (Minkowski sums of ellipsoids) in every "
          "pair of primitives, so that distances are smooth where faces, edges or axes lie parallel; they grow by at most "
          "3r (box), 2r (cylinder), r (capsule); meshes never"},
         {"exclude", "list", "[link or object, link or object] pairs", "none", "", "further pairs to leave out"},
         {"ignore_objects", "names", "objects", "none", "", "objects in no pair at all: markers MPs reach for or pass through"},
     }},
    {"graspables[]",
     "an object a hand can grasp, with fingers (joints) or by attachment (attach_mp, release_mp)",
     {
         {"object", "name", "an object", "required", "", "the object, graspable once"},
         {"hand", "name", "a link or frame", "required", "", "the hand"},
         {"grasp_point", "[x, y, z]", "", "[0, 0, 0]", "m", "in the hand frame"},
         {"object_point", "[x, y, z]", "", "[0, 0, 0]", "m", "in the object frame: where the grasp point should be"},
         {"joints", "names", "joints or joint groups", "joints or attach_mp/release_mp required", "",
          "the fingers: closed when all are below closed_below, open when their mean is above open_above"},
         {"closed_below", "number", "below open_above", "0.6", "rad", "all grasp joints below: closed"},
         {"open_above", "number", "above closed_below", "0.8", "rad", "mean above: open (release)"},
         {"attach_mp", "name", "an MP", "with release_mp", "",
          "a hand without fingers grasps when this MP is active (a > 0.5) with the grasp point within attach_distance of "
          "the object point"},
         {"release_mp", "name", "an MP other than attach_mp", "with attach_mp", "", "... and lets go when this MP is active"},
         {"attach_distance", "number", "> 0", "0.03", "m", "see attach_mp"},
     }},
    {"target",
     "where an object is to be put (summary place_error_m)",
     {
         {"object", "name", "an object", "required", "", "the object"},
         {"position", "[x, y, z]", "", "required", "m", "where, in the world"},
     }},
    {"parameters",
     "timing and the parameters of the layers",
     {
         {"dt", "number", "> 0", "0.025", "s", "control step"},
         {"duration", "number", "> 0, at least dt, at most 1e7 steps", "10", "s", "run length"},
         {"block_steps", "integer", "1 .. horizon_steps", "40", "steps",
          "T_s, a block (optimized and rho modes; rho: horizon_steps >= block_steps + 2)"},
         {"horizon_steps", "integer", ">= block_steps", "80", "steps", "T_h, the optimized horizon"},
         {"integrator", "map", "", "CVODE Adams at 1e-6", "", "the MP layer's ODE integrator (parameters.integrator)"},
         {"rmrc", "map", "", "defaults below", "", "the RMRC step, eq. 2-3 (parameters.rmrc)"},
         {"neuron", "map", "", "defaults below", "", "every neuron, eq. 4 (parameters.neuron)"},
         {"risk", "map", "", "defaults below", "", "eq. 12 (parameters.risk)"},
         {"tracker", "map", "", "defaults below", "", "the hand's Kalman filter (parameters.tracker)"},
         {"joint_limits", "map", "", "defaults below", "", "the joint-limit cost (parameters.joint_limits)"},
         {"disturbance", "map", "", "defaults below", "", "when a disturbance starts and ends (parameters.disturbance)"},
         {"receding_horizon", "map", "", "defaults below", "", "--mode rho and optimized (parameters.receding_horizon)"},
         {"plant", "map", "", "defaults below", "", "--plant dynamic (parameters.plant)"},
     }},
    {"parameters.integrator",
     "the MP layer's ODE integrator",
     {
         {"method", "string", "cvode_bdf, cvode_adams, arkode_erk, arkode_dirk, euler or rk4", "cvode_adams", "",
          "CVODE's BDF (dense Newton) or Adams, ARKODE's adaptive explicit (ERK) or diagonally implicit (DIRK, dense "
          "Newton) Runge-Kutta, or a fixed-step explicit Euler or classical RK4"},
         {"relative_tolerance", "number", "> 0", "1e-6", "", "CVODE's and ARKODE's relative tolerance"},
         {"absolute_tolerance", "number", "> 0", "1e-8", "", "CVODE's and ARKODE's absolute tolerance"},
         {"order", "integer", "0, or 2 .. 6 or 8 (ERK), 2 .. 5 (DIRK)", "0 (ARKODE's default, 4)", "", "ARKODE: the tableau's order"},
         {"step", "number", ">= 0", "0 (= dt)", "s", "Euler and RK4: the fixed step"},
         {"max_steps", "integer", "> 0", "20000", "", "CVODE, ARKODE: internal steps per control step"},
     }},
    {"parameters.rmrc",
     "the RMRC step (eq. 2-3)",
     {
         {"lambda", "number", "> 0", "0.001", "", "damping of the least-squares solve"},
         {"alpha", "number", ">= 0", "0.05", "", "weight of the null-space gradient"},
         {"collision_weight", "number", ">= 0", "1.0", "", "of the collision cost's gradient in it"},
         {"joint_limit_weight", "number", ">= 0", "1.0", "", "of the joint-limit cost's gradient in it"},
     }},
    {"parameters.neuron",
     "every neuron of the skills (eq. 4)",
     {
         {"tau", "number", "> 0", "0.2", "s", "time constant"},
         {"kappa", "number", ">= 0", "0", "", "cubic term"},
         {"slope", "number", "> 0", "4.0", "", "of the sigmoid f"},
         {"h", "number", "any", "-1.8", "", "resting level"},
         {"w0", "number", "any", "3.6", "", "self-excitation"},
     }},
    {"parameters.risk",
     "the risk of eq. 12",
     {
         {"alpha", "number", "> 0", "20", "1/m", "sensitivity"},
         {"beta", "number", "> 0", "0.3", "m", "distance of risk 0.5"},
         {"horizon", "number", "> 0, at most 1e5 steps", "20 steps (0.5 s at dt 0.025)", "s", "T_rho, how far the hand is extrapolated"},
     }},
    {"parameters.tracker",
     "the Kalman filter that tracks the hand",
     {
         {"acceleration_noise", "number", "> 0", "2.0", "m^2/s^3", "q: how fast a hand may change its velocity"},
         {"measurement_noise", "number", "> 0", "0.01", "m", "r: tracker noise (standard deviation)"},
         {"initial_velocity_std", "number", "> 0", "1.0", "m/s", "at the first sample"},
     }},
    {"parameters.joint_limits",
     "the joint-limit cost",
     {
         {"shape", "string", "border or centered", "border", "", "a cost near the limits only, or towards the range's centre"},
         {"margin_fraction", "number", "> 0, at most 0.5", "0.1", "", "f, of the joint range (border)"},
         {"weight", "number", ">= 0", "1.0", "", "w"},
     }},
    {"parameters.disturbance",
     "a disturbance starts when the risk exceeds onset_risk and ends when it has stayed below release_risk for "
     "release_time, or at once below release_risk when the tracked hand recedes from the protected objects faster than "
     "release_speed; meanwhile predictions hold at least held_risk",
     {
         {"onset_risk", "number", "> 0, below 1", "0.5", "", "the risk that starts a disturbance"},
         {"release_risk", "number", ">= 0, at most onset_risk", "0.25", "", "the risk below which it may end"},
         {"release_time", "number", ">= 0", "0.5", "s", "how long the risk must stay below release_risk"},
         {"release_speed", "number", ">= 0", "0.3", "m/s", "a hand receding faster ends it at once (0: off)"},
         {"held_risk", "number", ">= 0, at most 1", "1.0", "", "the risk predictions hold during a disturbance (--mode rho)"},
     }},
    {"parameters.receding_horizon",
     "--mode rho (and optimized: join_blend_steps)",
     {
         {"modeled_reaction_ms", "number", ">= 0", "1.0", "ms",
          "T_c, the modeled time to compute a reaction's first command (simulated clock: the reaction starts k = 1 + "
          "floor(T_c / dt) steps ahead)"},
         {"deadline_margin_steps", "integer", "0 .. block_steps - 1", "2", "steps",
          "how many steps before its block a still running optimization is interrupted (--realtime)"},
         {"resume_steps", "integer", "0 .. block_steps", "0 (= block_steps / 4)", "steps",
          "T_r, the steps of the predicted block that starts a reaction or ends it when the disturbance is released"},
         {"join_blend_steps", "integer", "0 .. horizon_steps", "8", "steps",
          "the steps over which a block's motion blends from the velocity of the block before (0: off)"},
     }},
    {"parameters.plant",
     "--plant dynamic: the computed-torque servo on Simbody",
     {
         {"servo_rate_hz", "number", "> 0", "1000", "Hz", "the servo's rate"},
         {"natural_frequency_hz", "number", "> 0", "10", "Hz", "of the error dynamics"},
         {"damping_ratio", "number", ">= 0", "1.0", "", "of the error dynamics (1: critically damped)"},
         {"integrator_accuracy", "number", "> 0", "1e-6", "", "relative accuracy of Simbody's Runge-Kutta-Merson integrator"},
         {"divergence", "map", "", "defaults below", "", "when the run stops (parameters.plant.divergence)"},
     }},
    {"parameters.plant.divergence",
     "the run stops (exit 5, summary.json plant_diverged) when a joint leaves its limits by more than limit_violation, lags "
     "its command by more than tracking_error, or a torque above effort_ratio times its URDF effort is asked for",
     {
         {"limit_violation", "number", "> 0", "0.2", "rad or m", "beyond the URDF limits"},
         {"tracking_error", "number", "> 0", "1.0", "rad or m", "command - measured"},
         {"effort_ratio", "number", "> 0", "1000", "", "requested |tau_i| / effort_i"},
         {"saturation_warning_steps", "integer", "> 0", "8", "steps", "a joint saturated this many steps in a row is a warning"},
     }},
    {"optimizer",
     "the horizon problem of eq. 11 (--mode optimized and rho, validate eks-ipopt)",
     {
         {"precision", "map", "", "defaults below", "", "the residuals' precisions (optimizer.precision)"},
         {"similarity", "map", "", "each graspable's hand at its grasp point, and its grasp joints", "",
          "the task-similarity terms (optimizer.similarity)"},
         {"eks", "map", "", "defaults below", "", "the Extended Kalman Smoother (optimizer.eks)"},
         {"transition_derivative", "string", "exact or finite_differences", "exact", "",
          "df/dq and df/da of the RMRC step (finite differences for checking)"},
     }},
    {"optimizer.precision",
     "square roots of the precisions (1 / sigma); the task and prior terms fall geometrically from start at t = 0 to end at "
     "t = T_h - 1",
     {
         {"transition_q", "number", "> 0", "300", "1/rad", "q_{t+1} - f(q_t, a_t)"},
         {"transition_a", "number", "> 0", "10", "", "a_{t+1} - a_t"},
         {"task_start", "number", "> 0", "100", "1/m, 1/rad", "similarity to the prior's hand poses and grasp joints at t = 0"},
         {"task_end", "number", "> 0", "3", "1/m, 1/rad", "... at t = T_h - 1"},
         {"prior_start", "number", "> 0", "100", "", "prior on (q, a) at t = 0"},
         {"prior_end", "number", "> 0", "0.3", "", "... at t = T_h - 1"},
         {"start_clamp", "number", "> 0", "1e4", "", "prior at t = 0: x_0 is the state the block starts in"},
         {"collision", "number", "> 0", "10", "", "multiplies the collision-cost residuals"},
         {"joint_limit", "number", "> 0", "10", "", "multiplies the joint-limit-cost residuals"},
     }},
    {"optimizer.similarity",
     "what the task-similarity terms compare with the prior",
     {
         {"frames", "list", "", "none", "", "points of links (optimizer.similarity.frames[])"},
         {"joints", "names", "joints or joint groups", "none", "", "joints"},
     }},
    {"optimizer.similarity.frames[]",
     "a point of a link",
     {
         {"link", "name", "a link or frame", "required", "", "the link"},
         {"point", "[x, y, z]", "", "the frame's origin", "m", "in the link (or frame)"},
     }},
    {"optimizer.eks",
     "the Extended Kalman Smoother",
     {
         {"max_sweeps", "integer", "> 0", "20", "", "sweeps per optimization"},
         {"initial_damping", "number", ">= 0", "1e-3", "", "mu of the first sweep (0: a plain Gauss-Newton sweep)"},
         {"step_tolerance", "number", "> 0", "1e-8", "", "stop when max |delta| falls below it"},
         {"relative_decrease_tolerance", "number", "> 0", "1e-10", "", "stop when a sweep gains less than this fraction of J"},
         {"progress_tolerance", "number", ">= 0", "1e-3", "", "... or less than this fraction of J(initial) - J (0: off)"},
         {"relinearization_tolerance", "number", ">= 0", "0", "", "max |x_t - x_lin,t| to reuse df/dx (0: always relinearize)"},
         {"threads", "integer", ">= 0", "0", "", "threads of the EKS, the caller's included (0: one per core)"},
         {"transition_curvature", "bool", "", "false", "", "add the positive part of the transition's activation curvature"},
         {"cost_curvature", "bool", "", "false", "", "add the positive part of the collision distances' own Hessians"},
         {"rollout", "bool", "", "true", "", "candidates rolled out through f with the model's transition residuals"},
     }},
    {"mps[]",
     "a linear-attractor MP on a task map (also replace_mps[])",
     {
         {"name", "string", "unique", "required", "", "the MP"},
         {"task", "map", "", "required", "", "its task map (mps[].task, by type)"},
         {"goal", "by task", "", "required (gaze: the target's origin)", "",
          "position: a point in the reference frame [m]; orientation: [roll, pitch, yaw] [rad]; joints: one value per joint "
          "or a robot.poses name (continuous joints: the nearest turn); gaze: a point in the target frame [m]; attachment: "
          "attached or released"},
         {"gain", "number", "> 0", "1.0", "1/s", "K of the attractor"},
         {"tracking_gain", "number", "> 0", "10.0", "1/s", "how an inactive MP follows the robot"},
         {"distance_scale", "number", "> 0", "0.2", "m or rad", "g = min(1, |offset| / scale), p likewise"},
         {"responsibility", "list", "", "none (always responsible)", "",
          "r: the product of its clauses (mps[].responsibility[])"},
     }},
    {"mps[].task (type: position)",
     "a point of a link, in a reference frame",
     {
         {"type", "string", "position", "required", "", ""},
         {"link", "name", "a link or frame", "required", "", "the moving link"},
         {"point", "[x, y, z]", "", "the frame's origin", "m", "in the link (or frame)"},
         {"reference", "name", "world, an object or a link", "world", "", "the frame the goal is in"},
     }},
    {"mps[].task (type: orientation)",
     "a link's (or frame's) orientation, in a reference frame",
     {
         {"type", "string", "orientation", "required", "", ""},
         {"link", "name", "a link or frame", "required", "", "the link"},
         {"reference", "name", "world, an object or a link", "world", "", "the frame the goal is in"},
     }},
    {"mps[].task (type: joints)",
     "joint values",
     {
         {"type", "string", "joints", "required", "", ""},
         {"joints", "names", "joints or joint groups", "required", "", "the joints (the error of a continuous one modulo 2 pi)"},
     }},
    {"mps[].task (type: gaze)",
     "an axis of a link pointed at a target",
     {
         {"type", "string", "gaze", "required", "", ""},
         {"link", "name", "a link or frame", "required", "", "the eye"},
         {"axis", "[x, y, z]", "", "[1, 0, 0]", "", "the gaze axis, in the link's (or frame's) axes"},
         {"target", "name", "an object or a link", "required", "", "what to look at"},
     }},
    {"mps[].task (type: attachment)",
     "moves nothing: g = 0 when the object is attached, or not (the close and open MPs of a hand without fingers)",
     {
         {"type", "string", "attachment", "required", "", ""},
         {"object", "name", "a graspable", "required", "", "the object"},
     }},
    {"mps[].responsibility[]",
     "a clause of an MP's or skill's responsibility: one of grasped, inside, outside",
     {
         {"object", "name", "an object", "required", "", "the object the clause is about"},
         {"grasped", "bool", "", "", "", "whether it is grasped"},
         {"inside", "map", "", "", "", "it is inside a world box (box)"},
         {"outside", "map", "", "", "", "it is outside a world box (box)"},
         {"softness", "number", "> 0", "0.01", "m", "the width of the box's logistic edges, so that r changes smoothly there"},
     }},
    {"box",
     "a world box of a responsibility clause",
     {
         {"min", "[x, y, z]", "", "required", "m", "its lower corner"},
         {"max", "[x, y, z]", "", "required", "m", "its upper corner"},
     }},
    {"skills[]",
     "a CTRNN: one neuron per child (eq. 4-10)",
     {
         {"name", "string", "unique", "required", "", "the skill"},
         {"goal", "name", "a child", "none", "", "the child whose goal distance is the skill's"},
         {"responsibility", "list", "", "none (always responsible)", "", "as an MP's (mps[].responsibility[])"},
         {"children", "list", "", "required", "", "its neurons (skills[].children[])"},
     }},
    {"skills[].children[]",
     "a neuron of the skill, driving a child node",
     {
         {"node", "name", "an MP or a skill", "required", "", "the child"},
         {"excitation", "number", "any", "0", "", "w^e (5)"},
         {"inhibition", "map", "sibling -> number", "none", "", "w^i by sibling (6)"},
         {"goal_distance", "map", "node -> number", "none", "", "w^g by node (7)"},
         {"responsibility", "number", "any", "0", "", "w^r (8)"},
         {"prediction_error", "number", "any", "0", "", "w^p (9)"},
         {"risk", "number", "any", "0", "", "w^rho (10); negative: the risk excites"},
     }},
    {"scene file",
     "a scene file (models/scenes)",
     {
         {"objects", "list", "", "required", "", "the environment objects (objects[])"},
     }},
    {"objects[]",
     "an environment object (a scene file's, or a scenario's objects)",
     {
         {"name", "string", "", "required", "", "the object"},
         {"shape", "string", "sphere, box, cylinder, capsule or mesh", "required", "", "its shape"},
         {"size", "[x, y, z]", "> 0", "box: required", "m", "a box's edge lengths"},
         {"radius", "number", "> 0", "sphere, cylinder, capsule: required", "m", "radius"},
         {"length", "number", "> 0", "cylinder, capsule: required", "m", "length along z"},
         {"file", "file", "", "mesh: required", "", "a mesh file (STL, OBJ, DAE)"},
         {"scale", "[x, y, z]", "> 0", "[1, 1, 1]", "", "a mesh's scale"},
         {"position", "[x, y, z]", "", "required", "m", "where, in the world"},
         {"rpy", "[x, y, z]", "", "[0, 0, 0]", "rad", "its orientation"},
     }},
};

/// Markdown table cell text: "|" escaped, "<" as an entity (not a tag).
std::string cell(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') out += '\\';
    if (c == '<')
      out += "&lt;";
    else
      out += c;
  }
  return out;
}

}  // namespace

const std::vector<KeySection>& keySections() { return kSections; }

const KeySection& keySection(std::string_view path) {
  for (const KeySection& section : kSections)
    if (section.path == path) return section;
  throw std::logic_error("scenario keys: no table for '" + std::string(path) + "'");
}

std::set<std::string> keyNames(std::string_view path) {
  std::set<std::string> names;
  for (const KeyInfo& info : keySection(path).keys) names.emplace(info.key);
  return names;
}

std::string keyReference() {
  std::string text;
  for (const KeySection& section : kSections) {
    std::string what = cell(section.what);
    if (!what.empty()) what[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(what[0])));
    text += "### `" + std::string(section.path) + "`\n\n" + what + ".\n\n";
    text += "| key | type | range | default | unit | meaning |\n|---|---|---|---|---|---|\n";
    for (const KeyInfo& k : section.keys)
      text += "| `" + std::string(k.key) + "` | " + cell(k.type) + " | " + cell(k.range) + " | " + cell(k.default_value) + " | " +
              cell(k.unit) + " | " + cell(k.meaning) + " |\n";
    text += "\n";
  }
  return text;
}

}  // namespace rhomp::scenario
