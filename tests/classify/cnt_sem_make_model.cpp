// Trains the built-in cnt-sem model from generated scenes (docs/classify.md):
//   cnt_sem_make_model classify/default_cnt_sem_model.json [scenes=200] [seed=1] [touching_max=1]
// The built-in one: 200 1 3 (more CNTs touching debris than the default scenes: no false positive held out).
#include <cstdlib>
#include <iostream>
#include <string>

#include "classify/pipeline.hpp"
#include "classify/sem_ground_truth.hpp"

int main(int argc, char** argv) {
  using namespace mrnav::classify;
  if (argc < 2) {
    std::cerr << "usage: cnt_sem_make_model OUT.json [scenes] [seed]\n";
    return 2;
  }
  const std::size_t scenes = argc > 2 ? std::stoul(argv[2]) : 200;
  const unsigned seed = argc > 3 ? static_cast<unsigned>(std::stoul(argv[3])) : 1u;
  const Pipeline pipeline = pipeline_from_name_or_file("cnt-sem");
  SemSceneOptions options;
  options.touching_max = argc > 4 ? std::stoul(argv[4]) : 1;
  const TrainingSet set = sem_training_set(pipeline, generate_sem_renders(scenes, seed, options));
  SvmClassifier model = train_sem_model(set);
  mrnav::json::Json report = model.training_report();
  report["scenes"] = scenes;
  report["seed"] = seed;
  report["touching_max"] = options.touching_max;
  model.set_training_report(report);
  model.save(argv[1]);
  std::cout << report.dump(1) << "\n";
  return 0;
}
