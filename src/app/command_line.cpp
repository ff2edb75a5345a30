#include "app/command_line.hpp"

#include <ostream>

#include <CLI/CLI.hpp>

namespace rhomp::app {

namespace {
constexpr const char* kPackagePathHelp =
    "Folder searched first for package://NAME/... meshes: it holds NAME/ or is NAME (repeatable; then "
    "ROS_PACKAGE_PATH, AMENT_PREFIX_PATH/share, the URDF's folder and its parents)";

/// --shard K/N of a study into `index` and `count` (the study checks 0 <= K < N).
void addShardOption(CLI::App* command, int& index, int& count, const std::string& help) {
  command->add_option_function<std::string>(
      "--shard",
      [&index, &count](const std::string& text) {
        const std::size_t slash = text.find('/');
        std::size_t end_k = 0, end_n = 0;
        try {
          if (slash == std::string::npos) throw std::invalid_argument(text);
          index = std::stoi(text.substr(0, slash), &end_k);
          count = std::stoi(text.substr(slash + 1), &end_n);
        } catch (const std::exception&) {
          throw CLI::ValidationError("--shard", "'" + text + "' is not K/N (e.g. 0/4, or $SLURM_ARRAY_TASK_ID/4)");
        }
        if (end_k != slash || end_n != text.size() - slash - 1)
          throw CLI::ValidationError("--shard", "'" + text + "' is not K/N (e.g. 0/4, or $SLURM_ARRAY_TASK_ID/4)");
      },
      help);
}
}  // namespace

CommandLine parseCommandLine(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CommandLine line;
  CLI::App app{"rhomp: receding-horizon optimized movement primitives"};
  app.set_version_flag("--version", std::string("rhomp ") + RHOMP_VERSION);
  app.require_subcommand(1);

  CLI::App* inspect_command = app.add_subcommand("inspect", "Degrees of freedom, joints, links, masses and collision pairs of a URDF");
  inspect_command->add_option("urdf", line.inspect.urdf, "URDF file")->required();
  inspect_command->add_option("--scene", line.inspect.scene, "Scene file whose objects add robot-environment pairs");
  inspect_command->add_flag("--json", line.inspect.json, "Print JSON instead of a table");
  inspect_command->add_flag("--pairs", line.inspect.pairs, "List the collision pairs with their distance at the home pose");
  inspect_command->add_option("--package-path", line.inspect.package_paths, kPackagePathHelp);
  inspect_command->add_option("--prune", line.inspect.prune_beyond,
                              "[m] leave out the self pairs that cannot come this close anywhere in the joint ranges "
                              "(as a run does with its collision margin)")
      ->check(CLI::PositiveNumber);
  inspect_command->add_option("--write-hulls", line.inspect.write_hulls,
                              "Write each collision mesh's convex hull to DIR/<mesh name>.obj (a light stand-in for heavy meshes)");
  inspect_command->add_option("--hull-tolerance", line.inspect.hull_tolerance,
                              "[m] hull points less than this outside are left out of the written hulls (0: the full hull)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);

  CLI::App* fk_command = app.add_subcommand("fk", "World pose and 6D Jacobian of a link (base at the origin)");
  fk_command->add_option("urdf", line.fk.urdf, "URDF file")->required();
  fk_command->add_option("--q", line.fk.q, "Joint values v1,v2,... in the order `inspect` lists the movable joints")->required();
  fk_command->add_option("--link", line.fk.link, "Link name")->required();
  fk_command->add_option("--point", line.fk.point, "Point x,y,z in the link frame (default: its origin)");
  fk_command->add_option("--package-path", line.fk.package_paths, kPackagePathHelp);

  CLI::App* run_command = app.add_subcommand("run", "Run a scenario closed loop and write run.csv and summary.json");
  run_command->add_option("scenario", line.run.scenario, "Scenario file (YAML)")->required();
  run_command->add_option("--mode", line.run.mode,
                          "reactive: the MP layer alone; optimized: blocks of T_s steps from the EKS-optimized horizon, "
                          "sequentially; rho: the interruptible receding horizon (the full system)")->capture_default_str();
  run_command->add_option("--plant", line.run.plant, "kinematic: commands executed exactly; dynamic: Simbody forward dynamics under computed torque")
      ->capture_default_str();
  run_command->add_flag("--realtime", line.run.realtime, "Pace the loop at dt on the wall clock (default: a simulated clock, runs repeat bit for bit)");
  run_command->add_option("--load", line.run.load,
                          "With --realtime: a competing process beside the run, busy (one core spinning) or alloc (memory "
                          "mapped, touched and unmapped as fast as it can)")
      ->check(CLI::IsMember({"none", "busy", "alloc"}))
      ->capture_default_str();
  run_command->add_option("--out", line.run.out, "Output folder (default results/<scenario name>)");
  run_command->add_flag("--json", line.run.json, "Print summary.json instead of the short summary");
  run_command->add_option("--package-path", line.run.package_paths, kPackagePathHelp);

  CLI::App* view_command = app.add_subcommand("view", "(Re)write DIR/view.html, the run's 3D replay page (one self-contained file)");
  view_command->add_option("dir", line.view.dir, "Run folder (run.csv, summary.json) of rhomp run")->required();

  CLI::App* keys_command = app.add_subcommand(
      "keys", "The scenario format's keys, a Markdown table per section (the reader's own tables; models/scenarios/README.md)");

  CLI::App* validate_command = app.add_subcommand("validate", "Validation studies; results under results/<scenario name>/");
  validate_command->require_subcommand(1);
  CLI::App* eks_ipopt_command =
      validate_command->add_subcommand("eks-ipopt", "EKS against Ipopt on sampled horizon problems: cases.csv, summary.json, summary.md");
  eks_ipopt_command
      ->add_option_function<std::vector<std::string>>(
          "scenarios",
          [&line](const std::vector<std::string>& files) {  // the first names the output folder
            line.eks_ipopt.scenario = files.front();
            line.eks_ipopt.more_scenarios.assign(files.begin() + 1, files.end());
          },
          "Scenario files (YAML); the cases are dealt to them in turn")
      ->required();
  eks_ipopt_command
      ->add_option("--sources", line.eks_ipopt.sources,
                   "Runs the start states come from: kinematic (the MP layer, risk 0), reactive, rho (closed loop, with the human)")
      ->delimiter(',')
      ->capture_default_str();
  eks_ipopt_command->add_option("--cases", line.eks_ipopt.cases, "Number of horizon problems")->capture_default_str();
  eks_ipopt_command->add_option("--seed", line.eks_ipopt.seed, "Seed of the object offsets")->capture_default_str();
  eks_ipopt_command->add_option("--out", line.eks_ipopt.out, "Output folder (default results/<scenario name>/eks-ipopt)");
  eks_ipopt_command->add_option("--object", line.eks_ipopt.object, "Environment object that is moved")->capture_default_str();
  eks_ipopt_command->add_option("--perturbation", line.eks_ipopt.perturbation, "Standard deviation of its offset per axis [m]")
      ->capture_default_str();
  eks_ipopt_command->add_option("--horizon-steps", line.eks_ipopt.horizon_steps, "Horizon length T_h (0: the scenario's)")
      ->capture_default_str();
  eks_ipopt_command->add_option("--ipopt-max-iterations", line.eks_ipopt.ipopt_max_iterations,
                                "Ipopt iteration limit of the soft (ground-truth) solve")
      ->capture_default_str();
  eks_ipopt_command->add_option("--hard-max-iterations", line.eks_ipopt.hard_max_iterations,
                                "Ipopt iteration limit of the hard-constraint form (0: skip it)")
      ->capture_default_str();
  eks_ipopt_command
      ->add_option_function<std::string>(
          "--ipopt-hessian",
          [&line](const std::string& name) {
            for (const ipopt::HessianMode mode : {ipopt::HessianMode::Exact, ipopt::HessianMode::Convexified,
                                                  ipopt::HessianMode::GaussNewton, ipopt::HessianMode::LimitedMemory})
              if (ipopt::toString(mode) == name) line.eks_ipopt.hessian = mode;
          },
          "Hessian of the soft Ipopt solves")
      ->check(CLI::IsMember({"exact", "convexified", "gauss-newton", "limited-memory"}))
      ->default_str(ipopt::toString(line.eks_ipopt.hessian));
  eks_ipopt_command->add_flag_callback("--no-polish", [&line] { line.eks_ipopt.polish = false; },
                                       "Do not start Ipopt from the EKS's solution as well");
  eks_ipopt_command->add_option("--eks-max-sweeps", line.eks_ipopt.eks_max_sweeps, "EKS sweep budget (0: the scenario's)")
      ->capture_default_str();
  eks_ipopt_command->add_option("--only-cases", line.eks_ipopt.only_cases,
                                "Solve only these cases (0-based) of the --cases sampled from --seed: the same problems as in the full study")
      ->delimiter(',');
  eks_ipopt_command->add_option("--threads", line.eks_ipopt.threads, "Threads of both solvers, the caller's included (0: one per core)")
      ->capture_default_str();
  addShardOption(eks_ipopt_command, line.eks_ipopt.shard_index, line.eks_ipopt.shard_count,
                 "Solve every N-th case starting at K (K = 0 .. N-1) into its own folder (default "
                 "results/<scenario name>/eks-ipopt-shard-K-of-N); rhomp validate merge joins the folders");
  eks_ipopt_command->add_option("--resume", line.eks_ipopt.resume,
                                "Folder of an unfinished study with the same options: keep its solved cases, solve the rest there");

  CLI::App* reaction_command = validate_command->add_subcommand(
      "reaction", "Wall-clock reaction latency of --mode rho over disturbances at random phases: trials.csv, summary.json, summary.md");
  reaction_command->add_option("scenario", line.reaction.scenario, "Scenario file (YAML) with a human hand")->required();
  reaction_command->add_option("--trials", line.reaction.trials, "Number of disturbance onsets (a few seconds of wall time each)")
      ->capture_default_str();
  reaction_command->add_option("--seed", line.reaction.seed, "Seed of the phase offsets")->capture_default_str();
  reaction_command->add_option("--out", line.reaction.out, "Output folder (default results/<scenario name>/reaction)");
  reaction_command->add_option("--load", line.reaction.load, "A competing process beside each measured run: none, busy, alloc")
      ->check(CLI::IsMember({"none", "busy", "alloc"}))
      ->capture_default_str();
  reaction_command->add_option("--margin", line.reaction.margin, "How long each trial runs on after the expected detection [s]")
      ->capture_default_str();

  CLI::App* claims_command = validate_command->add_subcommand(
      "claims", "The paper's claims: --mode reactive against --mode rho (dynamic plant, simulated clock): claims.md, claims.json");
  claims_command->add_option("scenarios", line.claims.scenarios, "Scenario file(s) (YAML): a comparison per scenario and seed")->required();
  claims_command->add_option("--out", line.claims.out,
                             "Output folder (default results/<scenario name>/claims; several comparisons: results/claims, a folder for each)");
  claims_command->add_option("--seeds", line.claims.seeds, "Seeds of each scenario's hand tracker: human_hand.seed, +1, ...")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  addShardOption(claims_command, line.claims.shard_index, line.claims.shard_count,
                 "Run every N-th comparison starting at K (K = 0 .. N-1) into its own folder (default results/claims-shard-K-of-N); "
                 "rhomp validate merge joins the folders");
  claims_command->add_option("--resume", line.claims.resume,
                             "Folder of an unfinished study with the same options: keep its comparisons, run the rest there");
  claims_command->add_option("--duration", line.claims.duration, "Run length [s] (0: the scenario's)")->capture_default_str();

  CLI::App* stiffness_command = validate_command->add_subcommand(
      "stiffness", "Integrators against the CTRNN and MP dynamics over tau and kappa: cells.csv, boundaries.csv, spectrum.csv, "
                   "summary.json, summary.md");
  stiffness_command->add_option("scenario", line.stiffness.scenario, "Scenario file (YAML; default: models/scenarios/candy.yaml of rhomp's data folder)");
  stiffness_command->add_option("--out", line.stiffness.out, "Output folder (default results/<scenario name>/stiffness)");
  stiffness_command->add_option("--grid", line.stiffness.grid, "full, or small (the test suite's, seconds)")->capture_default_str();
  stiffness_command->add_option("--systems", line.stiffness.systems, "Any of neuron, network, hierarchy (default all)")->delimiter(',');
  stiffness_command->add_option("--network-skill", line.stiffness.network_skill,
                                "Skill whose network is the 'network' system (default: the one with the most neurons driving only MPs)");
  stiffness_command->add_option("--duration", line.stiffness.duration, "Replayed part of the scenario's run [s] (0: all of it)")
      ->capture_default_str();
  stiffness_command->add_option("--methods", line.stiffness.methods,
                                "Integrators: euler, rk4 (one step per control step), cvode_bdf, cvode_adams, arkode_erk, arkode_dirk "
                                "(adaptive, at each tolerance); default all six")
      ->delimiter(',');
  stiffness_command->add_option("--tolerances", line.stiffness.tolerances, "Relative tolerances of the adaptive methods (absolute: 1/100 of each; default 1e-4,1e-6)")
      ->delimiter(',');
  stiffness_command->add_option("--activation-tolerance", line.stiffness.activation_tolerance,
                                "Largest activation error of an accurate cell (and of the recommendation)")
      ->capture_default_str();
  stiffness_command->add_option("--threads", line.stiffness.threads, "Units (neuron kappas, replay cells) run on this many threads")
      ->capture_default_str();
  addShardOption(stiffness_command, line.stiffness.shard_index, line.stiffness.shard_count,
                 "Compute every N-th unit starting at K (K = 0 .. N-1) into its own folder (default "
                 "results/<scenario name>/stiffness-shard-K-of-N); rhomp validate merge joins the folders");
  stiffness_command->add_option("--resume", line.stiffness.resume,
                                "Folder of an unfinished study with the same options: keep its units, compute the rest there");


  CLI::App* soak_command = validate_command->add_subcommand(
      "soak", "The full system (rho, dynamic plant, simulated clock) for an hour of the task repeated with a randomized human: "
              "minutes.csv, reaches.csv, summary.json, summary.md");
  soak_command->add_option("scenario", line.soak.scenario, "Scenario file (YAML) with a human hand and an object it reaches for")->required();
  soak_command->add_option("--duration", line.soak.duration, "Simulated time [s]")->capture_default_str()->check(CLI::PositiveNumber);
  soak_command->add_option("--seed", line.soak.seed, "Seed of the randomized human")->capture_default_str();
  soak_command->add_option("--seeds", line.soak.seeds, "Soaks of the seeds --seed, --seed + 1, ... (each one long run; several: a folder seed-<seed> each)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  soak_command->add_option("--out", line.soak.out, "Output folder (default results/<scenario name>/soak; several seeds: .../soak-seeds)");
  addShardOption(soak_command, line.soak.shard_index, line.soak.shard_count,
                 "Run every N-th seed starting at K (K = 0 .. N-1) into its own folder (default "
                 "results/<scenario name>/soak-shard-K-of-N); rhomp validate merge joins the folders");
  soak_command->add_option("--resume", line.soak.resume,
                           "Folder of an unfinished study with the same options: keep its seeds, run the rest there");

  CLI::App* merge_command = validate_command->add_subcommand(
      "merge", "Join the shard folders of one study (rhomp validate eks-ipopt|stiffness|claims|soak --shard K/N) into its single-process output");
  merge_command->add_option("folders", line.merge.folders, "Shard folders (each with its study.json)")->required();
  merge_command->add_option("--out", line.merge.out, "Output folder")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& help) {
    line.exit_code = app.exit(help, out, err);
    return line;
  } catch (const CLI::CallForAllHelp& help) {
    line.exit_code = app.exit(help, out, err);
    return line;
  } catch (const CLI::CallForVersion& version) {
    line.exit_code = app.exit(version, out, err);
    return line;
  } catch (const CLI::ParseError& error) {
    err << "rhomp: error: " << error.what() << " (see rhomp --help)\n";
    line.exit_code = 2;
    return line;
  }
  using Command = CommandLine::Command;
  if (*inspect_command) line.command = Command::Inspect;
  if (*fk_command) line.command = Command::Fk;
  if (*keys_command) line.command = Command::Keys;
  if (*run_command) line.command = Command::Run;
  if (*view_command) line.command = Command::View;
  if (*eks_ipopt_command) line.command = Command::ValidateEksIpopt;
  if (*reaction_command) line.command = Command::ValidateReaction;
  if (*claims_command) line.command = Command::ValidateClaims;
  if (*stiffness_command) line.command = Command::ValidateStiffness;
  if (*soak_command) line.command = Command::ValidateSoak;
  if (*merge_command) line.command = Command::ValidateMerge;
  return line;
}

}  // namespace rhomp::app
