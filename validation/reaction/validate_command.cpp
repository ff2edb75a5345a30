/// @file
/// `rhomp validate reaction SCENARIO [--trials N] [--seed S] [--out DIR] [--margin SECONDS] [--load none|busy|alloc]`.

#include <iostream>

#include "app/commands.hpp"
#include "reaction/reaction_latency.hpp"

namespace rhomp::app {

int runValidateReaction(const ValidateReactionOptions& options) {
  validation::ReactionOptions settings;
  settings.scenario = options.scenario;
  settings.trials = options.trials;
  settings.seed = options.seed;
  settings.out = options.out;
  settings.margin = options.margin;
  settings.load = options.load;
  const validation::ReactionSummary summary = validation::runReactionValidation(settings, std::cerr);
  std::cout << validation::reactionSummaryJson(summary, settings) << "\n";
  std::cerr << "rhomp: results are in " << summary.out << "/ (trials.csv, summary.json, summary.md, runs/)\n";
  return 0;
}

}  // namespace rhomp::app
