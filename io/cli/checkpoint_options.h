// The checkpoint options of `ehlc control` and `ehlc run` (io/files/checkpoint.h, docs/runtime.md).
#pragma once

#include <CLI/CLI.hpp>

#include "cli_checks.h"
#include "ehlc/io/files/checkpoint.h"

namespace ehlc::cli {

/// --checkpoint PATH, --checkpoint-every SECONDS and --resume PATH into `o`.
inline void add_checkpoint_options(CLI::App& cmd, io::CheckpointOptions& o) {
  cmd.add_option("--checkpoint", o.path,
                 "Save the learnt compensator to this .ehlc every --checkpoint-every seconds and at the end, "
                 "atomically, from a low-priority thread (and PATH.json: which snapshot it is)");
  cmd.add_option("--checkpoint-every", o.every_s, "Wall-clock seconds between checkpoints")
      ->check(io::FiniteRange(0.01, 86400.0))
      ->capture_default_str();
  cmd.add_option("--resume", o.resume,
                 "Start the compensator from this checkpoint (.ehlc) instead of the run's own starting model: "
                 "the learnt model, not the plant's state")
      ->check(CLI::ExistingFile);
}

}  // namespace ehlc::cli
