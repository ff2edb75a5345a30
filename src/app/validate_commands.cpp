/// @file
/// `rhomp validate eks-ipopt | reaction | claims | stiffness | soak`: each study of validation/
/// run with the options the command line filled, its summary as JSON on stdout.

#include <iostream>

#include "app/commands.hpp"
#include "claims/claims.hpp"
#include "common/data_directory.hpp"
#include "distributed/study_folder.hpp"

namespace rhomp::app {

namespace {
/// What a shard of a study (--shard K/N) prints: where it is, and how its study is completed.
int reportShard(int index, int count, const std::string& out) {
  std::cout << "{\"shard\": \"" << index << "/" << count << "\", \"out\": \"" << out << "\"}\n";
  std::cerr << "rhomp: shard " << index << "/" << count << " is in " << out << "/; rhomp validate merge joins the shard folders\n";
  return 0;
}
}  // namespace

int runValidateEksIpopt(const validation::EksIpoptOptions& options) {
  const validation::EksIpoptSummary summary = validation::runEksIpoptValidation(options, std::cerr);
  if (!summary.root) return 0;  // an MPI rank > 0: rank 0 reports
  std::cout << validation::summaryJson(summary, options) << "\n";
  std::cerr << "rhomp: results are in " << summary.out << "/ (cases.csv, summary.json, summary.md)\n";
  return 0;
}

int runValidateReaction(const validation::ReactionOptions& options) {
  const validation::ReactionSummary summary = validation::runReactionValidation(options, std::cerr);
  std::cout << validation::reactionSummaryJson(summary, options) << "\n";
  std::cerr << "rhomp: results are in " << summary.out << "/ (trials.csv, summary.json, summary.md, runs/)\n";
  return 0;
}

int runValidateClaims(const validation::ClaimsOptions& options) {
  const validation::ClaimsStudy study = validation::runClaimsStudy(options, std::cerr);
  if (!study.root) return 0;  // an MPI rank > 0: rank 0 reports
  if (!study.complete) return reportShard(options.shard_index, options.shard_count, study.out);
  std::cout << study.json << "\n";
  if (study.units == 1)
    std::cerr << "rhomp: results are in " << study.out << "/ (claims.md, claims.json, reactive/, rho/)\n";
  else
    std::cerr << "rhomp: results are in " << study.out << "/ (claims.md, claims.json: the overview of " << study.units
              << " comparisons, each in its folder)\n";
  return 0;
}

int runValidateStiffness(const validation::StiffnessOptions& options) {
  validation::StiffnessOptions settings = options;
  if (settings.scenario.empty()) settings.scenario = dataPath("models/scenarios/candy.yaml");
  const validation::StiffnessSummary summary = validation::runStiffnessStudy(settings, std::cerr);
  if (!summary.root) return 0;  // an MPI rank > 0: rank 0 reports
  if (!summary.complete) return reportShard(settings.shard_index, settings.shard_count, summary.out);
  std::cout << validation::summaryJson(summary) << "\n";
  std::cerr << "rhomp: results are in " << summary.out
            << "/ (cells.csv, boundaries.csv, spectrum.csv, spectrum_grid.csv, summary.json, summary.md)\n";
  return 0;
}

int runValidateSoak(const validation::SoakOptions& options) {
  const validation::SoakStudy study = validation::runSoakStudy(options, std::cerr);
  if (!study.root) return 0;  // an MPI rank > 0: rank 0 reports
  if (!study.complete) return reportShard(options.shard_index, options.shard_count, study.out);
  std::cout << study.json << "\n";
  if (study.units == 1)
    std::cerr << "rhomp: results are in " << study.out << "/ (minutes.csv, reaches.csv, summary.json, summary.md)\n";
  else
    std::cerr << "rhomp: results are in " << study.out << "/ (summary.json, summary.md: the overview of " << study.units
              << " seeds, each in seed-<seed>/)\n";
  return 0;
}

int runValidateMerge(const MergeOptions& options) {
  const std::string kind = options.folders.empty() ? std::string() : validation::studyKind(options.folders.front());
  if (kind == "claims" || kind == "soak") {
    const std::string json = kind == "claims" ? validation::mergeClaimsShards(options.folders, options.out).json
                                              : validation::mergeSoakShards(options.folders, options.out).json;
    std::cout << json << "\n";
    std::cerr << "rhomp: " << options.folders.size() << " " << kind << " shard folder(s) merged; results are in " << options.out
              << "/ (" << (kind == "claims" ? "claims.md, claims.json" : "summary.json, summary.md") << ", study.json, a folder per "
              << (kind == "claims" ? "comparison" : "seed") << ")\n";
    return 0;
  }
  if (kind == "stiffness") {
    const validation::StiffnessSummary summary = validation::mergeStiffnessShards(options.folders, options.out);
    std::cout << validation::summaryJson(summary) << "\n";
    std::cerr << "rhomp: " << options.folders.size() << " stiffness shard folder(s) merged; results are in " << summary.out
              << "/ (cells.csv, boundaries.csv, spectrum.csv, spectrum_grid.csv, summary.json, summary.md, study.json)\n";
    return 0;
  }
  const validation::EksIpoptSummary summary = validation::mergeEksIpoptShards(options.folders, options.out);
  std::cout << "{\"cases\": " << summary.cases.size() << ", \"folders\": " << options.folders.size() << "}\n";
  std::cerr << "rhomp: " << summary.cases.size() << " cases of " << options.folders.size() << " shard folder(s) merged; results are in "
            << summary.out << "/ (cases.csv, summary.json, summary.md, study.json)\n";
  return 0;
}

}  // namespace rhomp::app
