/// @file
/// The `rhomp` command: parses the command line and reports errors as one line on stderr.

#include <iostream>

#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "common/input_error.hpp"
#include "ode/integrator.hpp"

namespace {
constexpr const char* kPackagePathHelp =
    "Folder searched first for package://NAME/... meshes: it holds NAME/ or is NAME (repeatable; then "
    "ROS_PACKAGE_PATH, AMENT_PREFIX_PATH/share, the URDF's folder and its parents)";
}

int main(int argc, char** argv) {
  CLI::App app{"rhomp: receding-horizon optimized movement primitives"};
  app.set_version_flag("--version", std::string("rhomp ") + RHOMP_VERSION);
  app.require_subcommand(1);

  rhomp::app::InspectOptions inspect;
  CLI::App* inspect_command = app.add_subcommand("inspect", "Degrees of freedom, joints, links, masses and collision pairs of a URDF");
  inspect_command->add_option("urdf", inspect.urdf, "URDF file")->required();
  inspect_command->add_option("--scene", inspect.scene, "Scene file whose objects add robot-environment pairs");
  inspect_command->add_flag("--json", inspect.json, "Print JSON instead of a table");
  inspect_command->add_flag("--pairs", inspect.pairs, "List the collision pairs with their distance at the home pose");
  inspect_command->add_option("--package-path", inspect.package_paths, kPackagePathHelp);
  inspect_command->add_option("--prune", inspect.prune_beyond,
                              "[m] leave out the self pairs that cannot come this close anywhere in the joint ranges "
                              "(as a run does with its collision margin)")
      ->check(CLI::PositiveNumber);
  inspect_command->add_option("--write-hulls", inspect.write_hulls,
                              "Write each collision mesh's convex hull to DIR/<mesh name>.obj (a light stand-in for heavy meshes)");
  inspect_command->add_option("--hull-tolerance", inspect.hull_tolerance,
                              "[m] hull points less than this outside are left out of the written hulls (0: the full hull)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);

  rhomp::app::FkOptions fk;
  CLI::App* fk_command = app.add_subcommand("fk", "World pose and 6D Jacobian of a link (base at the origin)");
  fk_command->add_option("urdf", fk.urdf, "URDF file")->required();
  fk_command->add_option("--q", fk.q, "Joint values v1,v2,... in the order `inspect` lists the movable joints")->required();
  fk_command->add_option("--link", fk.link, "Link name")->required();
  fk_command->add_option("--point", fk.point, "Point x,y,z in the link frame (default: its origin)");
  fk_command->add_option("--package-path", fk.package_paths, kPackagePathHelp);

  rhomp::app::RunOptions run;
  CLI::App* run_command = app.add_subcommand("run", "Run a scenario closed loop and write run.csv and summary.json");
  run_command->add_option("scenario", run.scenario, "Scenario file (YAML)")->required();
  run_command->add_option("--mode", run.mode,
                          "reactive: the MP layer alone; optimized: blocks of T_s steps from the EKS-optimized horizon, "
                          "sequentially; rho: the interruptible receding horizon (the full system)")->capture_default_str();
  run_command->add_option("--plant", run.plant, "kinematic: commands executed exactly; dynamic: Simbody forward dynamics under computed torque")
      ->capture_default_str();
  run_command->add_flag("--realtime", run.realtime, "Pace the loop at dt on the wall clock (default: a simulated clock, runs repeat bit for bit)");
  run_command->add_option("--out", run.out, "Output folder (default results/<scenario name>)");
  run_command->add_flag("--json", run.json, "Print summary.json instead of the short summary");
  run_command->add_option("--package-path", run.package_paths, kPackagePathHelp);

  rhomp::app::ViewOptions view;
  CLI::App* view_command = app.add_subcommand("view", "(Re)write DIR/view.html, the run's 3D replay page (one self-contained file)");
  view_command->add_option("dir", view.dir, "Run folder (run.csv, summary.json) of rhomp run")->required();

  rhomp::app::ValidateEksIpoptOptions eks_ipopt;
  CLI::App* validate_command = app.add_subcommand("validate", "Validation studies; results under results/<scenario name>/");
  validate_command->require_subcommand(1);
  CLI::App* eks_ipopt_command =
      validate_command->add_subcommand("eks-ipopt", "EKS against Ipopt on sampled horizon problems: cases.csv, summary.json, summary.md");
  eks_ipopt_command->add_option("scenarios", eks_ipopt.scenarios, "Scenario files (YAML); the cases are dealt to them in turn")
      ->required();
  eks_ipopt_command
      ->add_option("--sources", eks_ipopt.sources,
                   "Runs the start states come from: kinematic (the MP layer, risk 0), reactive, rho (closed loop, with the human)")
      ->delimiter(',')
      ->capture_default_str();
  eks_ipopt_command->add_option("--cases", eks_ipopt.cases, "Number of horizon problems")->capture_default_str();
  eks_ipopt_command->add_option("--seed", eks_ipopt.seed, "Seed of the object offsets")->capture_default_str();
  eks_ipopt_command->add_option("--out", eks_ipopt.out, "Output folder (default results/<scenario name>/eks-ipopt)");
  eks_ipopt_command->add_option("--object", eks_ipopt.object, "Environment object that is moved")->capture_default_str();
  eks_ipopt_command->add_option("--perturbation", eks_ipopt.perturbation, "Standard deviation of its offset per axis [m]")
      ->capture_default_str();
  eks_ipopt_command->add_option("--horizon-steps", eks_ipopt.horizon_steps, "Horizon length T_h (0: the scenario's)")
      ->capture_default_str();
  eks_ipopt_command->add_option("--ipopt-max-iterations", eks_ipopt.ipopt_max_iterations,
                                "Ipopt iteration limit of the soft (ground-truth) solve")
      ->capture_default_str();
  eks_ipopt_command->add_option("--hard-max-iterations", eks_ipopt.hard_max_iterations,
                                "Ipopt iteration limit of the hard-constraint form (0: skip it)")
      ->capture_default_str();
  eks_ipopt_command->add_option("--ipopt-hessian", eks_ipopt.ipopt_hessian, "Hessian of the soft Ipopt solves")
      ->check(CLI::IsMember({"exact", "convexified", "gauss-newton", "limited-memory"}))
      ->capture_default_str();
  eks_ipopt_command->add_flag("--no-polish", eks_ipopt.no_polish, "Do not start Ipopt from the EKS's solution as well");
  eks_ipopt_command->add_option("--eks-max-sweeps", eks_ipopt.eks_max_sweeps, "EKS sweep budget (0: the scenario's)")
      ->capture_default_str();
  eks_ipopt_command->add_option("--only-cases", eks_ipopt.only_cases,
                                "Solve only these cases (0-based) of the --cases sampled from --seed: the same problems as in the full study")
      ->delimiter(',');
  eks_ipopt_command->add_option("--threads", eks_ipopt.threads, "Threads of both solvers, the caller's included (0: one per core)")
      ->capture_default_str();

  rhomp::app::ValidateReactionOptions reaction;
  CLI::App* reaction_command = validate_command->add_subcommand(
      "reaction", "Wall-clock reaction latency of --mode rho over disturbances at random phases: trials.csv, summary.json, summary.md");
  reaction_command->add_option("scenario", reaction.scenario, "Scenario file (YAML) with a human hand")->required();
  reaction_command->add_option("--trials", reaction.trials, "Number of disturbance onsets (a few seconds of wall time each)")
      ->capture_default_str();
  reaction_command->add_option("--seed", reaction.seed, "Seed of the phase offsets")->capture_default_str();
  reaction_command->add_option("--out", reaction.out, "Output folder (default results/<scenario name>/reaction)");
  reaction_command->add_option("--margin", reaction.margin, "How long each trial runs on after the expected detection [s]")
      ->capture_default_str();

  rhomp::app::ValidateClaimsOptions claims;
  CLI::App* claims_command = validate_command->add_subcommand(
      "claims", "The paper's claims: --mode reactive against --mode rho (dynamic plant, simulated clock): claims.md, claims.json");
  claims_command->add_option("scenario", claims.scenario, "Scenario file (YAML)")->required();
  claims_command->add_option("--out", claims.out, "Output folder (default results/<scenario name>/claims)");
  claims_command->add_option("--duration", claims.duration, "Run length [s] (0: the scenario's)")->capture_default_str();

  rhomp::app::ValidateStiffnessOptions stiffness;
  CLI::App* stiffness_command = validate_command->add_subcommand(
      "stiffness", "Integrators against the CTRNN and MP dynamics over tau and kappa: cells.csv, boundaries.csv, spectrum.csv, "
                   "summary.json, summary.md");
  stiffness_command->add_option("scenario", stiffness.scenario, "Scenario file (YAML; default: models/scenarios/candy.yaml of rhomp's data folder)");
  stiffness_command->add_option("--out", stiffness.out, "Output folder (default results/<scenario name>/stiffness)");
  stiffness_command->add_option("--grid", stiffness.grid, "full, or small (the test suite's, seconds)")->capture_default_str();
  stiffness_command->add_option("--systems", stiffness.systems, "Any of neuron, network, hierarchy (default all)")->delimiter(',');
  stiffness_command->add_option("--network-skill", stiffness.network_skill,
                                "Skill whose network is the 'network' system (default: the one with the most neurons driving only MPs)");
  stiffness_command->add_option("--duration", stiffness.duration, "Replayed part of the scenario's run [s] (0: all of it)")
      ->capture_default_str();
  stiffness_command->add_option("--tolerances", stiffness.tolerances, "CVODE relative tolerances (absolute: 1/100 of each; default 1e-4,1e-6)")
      ->delimiter(',');
  stiffness_command->add_option("--activation-tolerance", stiffness.activation_tolerance,
                                "Largest activation error of an accurate cell (and of the recommendation)")
      ->capture_default_str();
  stiffness_command->add_option("--threads", stiffness.threads, "Replay cells run on this many threads")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    return app.exit(help);
  } catch (const CLI::CallForVersion& version) {
    return app.exit(version);
  } catch (const CLI::ParseError& error) {
    std::cerr << "rhomp: error: " << error.what() << " (see rhomp --help)\n";
    return 2;
  }
  try {
    if (*inspect_command) return rhomp::app::runInspect(inspect);
    if (*fk_command) return rhomp::app::runFk(fk);
    if (*run_command) return rhomp::app::runScenario(run);
    if (*view_command) return rhomp::app::runView(view);
    if (*eks_ipopt_command) return rhomp::app::runValidateEksIpopt(eks_ipopt);
    if (*reaction_command) return rhomp::app::runValidateReaction(reaction);
    if (*claims_command) return rhomp::app::runValidateClaims(claims);
    if (*stiffness_command) return rhomp::app::runValidateStiffness(stiffness);
  } catch (const rhomp::InputError& error) {
    std::cerr << "rhomp: error: " << error.what() << "\n";
    return 2;
  } catch (const rhomp::ode::IntegrationError& error) {
    std::cerr << "rhomp: integration failed: " << error.what() << "\n";
    return 4;
  } catch (const std::exception& error) {
    std::cerr << "rhomp: internal error: " << error.what() << "\n";
    return 3;
  }
  return 1;
}
