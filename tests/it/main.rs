//! All integration tests of spair, one module per capability, in one test binary
//! (one link instead of one per file). Run one module with
//! `cargo test --test it MODULE::`; data files are found from `CARGO_MANIFEST_DIR`.

mod bad_inputs;
mod bag;
mod baxter_sim;
mod cli_monitor;
mod cli_report;
mod cli_segment;
mod diagnoser;
mod fuzz_corpus;
mod gp;
mod hmm_geweke;
mod hmm_messages;
mod hmm_reference;
mod hmm_sampler;
mod hmm_sweep_paths;
mod kitting_budget;
mod kitting_nodes;
mod kitting_people;
mod kitting_pipeline;
mod kitting_world;
mod mcap;
mod model_file;
mod model_file_hardening;
mod monitor;
mod monitor_alloc;
mod monitor_tcp;
mod ms2l_ablation;
mod ms2l_learning;
mod ms2l_models;
mod ms2l_oracle;
mod ms2l_run_rule;
mod ms2l_world;
mod nav_maps;
mod navigation;
mod outcome;
mod primitives;
mod recovery;
mod robot_kinematics;
mod signal_csv;
mod task_graph;
mod threshold_trim;
