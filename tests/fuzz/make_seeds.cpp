// Writes seed rule-base files for the fuzzers: small models of 1 to 5 inputs with learnt,
// interpolated and null rules, uniform and irregular partitions, both null policies.
#include <cstdio>
#include <string>
#include <vector>

#include "ehlc/fuzzy/completion.h"
#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/fuzzy/persistence.h"
#include "ehlc/numeric/random.h"

int main(int argc, char** argv) {
  using namespace ehlc::fuzzy;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  for (std::size_t n = 1; n <= 5; ++n) {
    std::vector<Partition> inputs;
    for (std::size_t j = 0; j < n; ++j) {
      const std::string name = "x" + std::to_string(j);
      if (j % 2 == 0) {
        inputs.push_back(Partition::uniform(name, -1.0, 1.0, 2 + j));
      } else {
        inputs.push_back(Partition::from_centres(name, {-1.0, -0.1, 0.0, 0.7}));
      }
    }
    RuleBase rb(std::move(inputs), "u", n % 2 == 0 ? NullPolicy::kAsZero : NullPolicy::kExclude);
    ehlc::numeric::Random rng(n);
    const OnlineLearner learner(LearningConfig{});
    std::vector<double> x(n);
    for (int s = 0; s < 3; ++s) {
      for (auto& v : x) v = rng.uniform(-1.0, 1.0);
      (void)learner.update(rb, x, rng.uniform(-3.0, 3.0));
    }
    complete_by_interpolation(rb);
    perturb_to_null(rb, 0.2, n);
    save_rule_base(rb, std::string(argv[1]) + "/seed" + std::to_string(n) + ".ehlc");
  }
  return 0;
}
