#include "classify/sem_ground_truth.hpp"

#include <map>

#include "core/error.hpp"

namespace mrnav::classify {

std::vector<int> match_truth_objects(const ComponentSet& components, const Volume<std::int32_t>& truth_labels) {
  if (components.geometry.dims != truth_labels.dims()) {
    throw Error(ErrorCode::kInvalidInput, "sem ground truth: the components' grid differs from the truth labels'");
  }
  const std::int32_t* l = truth_labels.voxels().data();
  std::vector<int> out;
  out.reserve(components.components.size());
  for (const Component& c : components.components) {
    std::map<std::int32_t, std::size_t> votes;
    for (const VoxelRun& r : c.runs) {
      for (std::size_t i = r.start; i < r.start + r.length; ++i) {
        if (l[i] > 0) ++votes[l[i]];
      }
    }
    int best = -1;
    std::size_t most = 0;
    for (const auto& [label, n] : votes) {
      if (n > most) {
        most = n;
        best = label - 1;
      }
    }
    out.push_back(best);
  }
  return out;
}

TrainingSet sem_training_set(const Pipeline& pipeline, const std::vector<SemRender>& renders) {
  TrainingSet set;
  set.feature_names = pipeline.feature_names();
  for (const SemRender& r : renders) {
    const PipelineResult result = pipeline.run(r.image);
    const std::vector<int> match = match_truth_objects(result.components, r.truth_labels);
    for (std::size_t c = 0; c < match.size(); ++c) {
      if (match[c] < 0) {
        set.add(result.feature_rows[c], kDebrisLabel);
        continue;
      }
      const SemObjectTruth& t = r.objects[static_cast<std::size_t>(match[c])];
      // Mostly debris with a tube attached: debris (not an isolated CNT to
      // handle); mostly a tube crossing or touching another: left out.
      if (!t.isolated) {
        if (t.class_name != "cnt") set.add(result.feature_rows[c], kDebrisLabel);
        continue;
      }
      // A piece of a tube (a blurred tip broken off) is neither a CNT to find nor debris.
      if (t.class_name == "cnt" && 2 * result.components.components[c].voxel_count < t.pixel_count) continue;
      set.add(result.feature_rows[c], t.class_name == "cnt" ? kCntLabel : kDebrisLabel);
    }
  }
  return set;
}

std::vector<SemRender> generate_sem_renders(std::size_t scenes, unsigned seed, const SemSceneOptions& options) {
  std::mt19937 rng(seed);
  std::vector<SemRender> out;
  for (std::size_t s = 0; s < scenes + scenes / 10 + 1; ++s) {
    const SemScene scene = s < scenes ? random_sem_scene(options, rng) : bare_substrate_scene(options, rng);
    out.push_back(render_sem_scene(scene, static_cast<unsigned>(rng())));
  }
  return out;
}

LabelledImage to_labelled_image(const SemRender& render, const std::string& name) {
  LabelledImage im;
  im.name = name;
  im.grey = render.image;
  im.pixel_size_m = render.image.geometry().spacing_m[0];
  for (const SemObjectTruth& t : render.objects) {
    if (t.pixel_count == 0) continue;
    LabelledObject o;
    o.class_name = t.class_name;
    o.centroid_px = t.centroid_px;
    o.bbox_px = t.bbox_px;
    o.extra = {{"kind", t.kind},
               {"endpoints_px", {{t.endpoints_px[0][0], t.endpoints_px[0][1]}, {t.endpoints_px[1][0], t.endpoints_px[1][1]}}},
               {"length_m", t.length_m},
               {"isolated", t.isolated},
               {"crossing", t.crossing}};
    im.objects.push_back(std::move(o));
  }
  return im;
}

SvmClassifier train_sem_model(const TrainingSet& set) {
  SvmParameters base;
  base.kernel = SvmKernel::kRbf;
  // CNTs sit within 1 % of the top of PC_E's range (1 - PC_E ~ 1e-3 against
  // debris' 0.01-1): the kernel needs to resolve that, so gamma goes to 2^9.
  GridSearchOptions options;
  options.log2_gamma_max = 9;
  const GridSearchResult grid = grid_search(set, base, options);
  SvmClassifier model = SvmClassifier::train(set, grid.best);
  std::size_t cnt = 0;
  for (int l : set.labels) cnt += l == kCntLabel;
  model.set_training_report({{"pipeline", "cnt-sem"},
                             {"samples", set.samples.size()},
                             {"cnt_samples", cnt},
                             {"debris_samples", set.samples.size() - cnt},
                             {"grid_search", grid.to_json()}});
  return model;
}

}  // namespace mrnav::classify
