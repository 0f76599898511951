//! The pipeline under measurement: started as `up` starts it, every process recording its
//! histograms, and sampled from `/proc` while it runs.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use shmfusion_runtime::bench::{read_dir, Recorded};

use shmfusion_config::Role;

use super::helpers;
use super::procstat::Usage;
use super::Env;
use crate::up::{Failure, Pipeline};

/// How often CPU time and memory are read while the pipeline runs.
const SAMPLE_PERIOD_S: f64 = 0.25;

pub struct PipelineRun {
    /// Every process's figures file, by process name.
    pub recorded: BTreeMap<String, Recorded>,
    /// CPU and memory of every process, in start order.
    pub usage: Vec<Usage>,
    /// Whether every process exited with status 0 and none was restarted.
    pub all_clean: bool,
    pub mcap_path: PathBuf,
}

pub fn run(env: &Env, duration_s: f64) -> anyhow::Result<PipelineRun> {
    let dir = env.phase_dir("pipeline")?;
    let extra = vec![
        "--wait-mode".to_string(),
        env.mode.name().to_string(),
        "--bench-out".to_string(),
        dir.display().to_string(),
    ];
    env.progress.set_message("starting the pipeline");
    let (mut pipeline, started) = Pipeline::start(&env.setup, &env.shutdown, &extra);
    let measured = started.map_err(|e| match e {
        Failure::Usage(e) | Failure::Run(e) => e,
    });
    let measured = measured.and_then(|()| {
        // The latency path: what samples travel through up to the fused state.
        for child in &pipeline.children {
            let on_path = env
                .setup
                .config
                .process(&child.spec.name)
                .is_some_and(|p| matches!(p.role, Role::Sensor(_) | Role::Fusion(_)));
            if on_path {
                helpers::make_realtime(env, &child.spec.name, child.pid())?;
            }
        }
        let mut usage: Vec<Usage> = pipeline
            .children
            .iter()
            .filter_map(|c| c.pid().map(|pid| Usage::new(&c.spec.name, pid)))
            .collect();
        let start = Instant::now();
        while !env.shutdown.requested() {
            let left = duration_s - start.elapsed().as_secs_f64();
            if left <= 0.0 {
                break;
            }
            env.progress.set_message(format!(
                "pipeline, {} mode: {:.0} of {duration_s:.0} s",
                env.mode,
                start.elapsed().as_secs_f64()
            ));
            pipeline.supervise(&env.shutdown, Some(left.min(SAMPLE_PERIOD_S)))?;
            for u in &mut usage {
                u.sample();
            }
        }
        Ok(usage)
    });
    env.progress.set_message("stopping the pipeline");
    pipeline.stop();
    let usage = measured?;
    env.progress.inc(1);
    let restarted = pipeline.children.iter().any(|c| c.restarts > 0);
    Ok(PipelineRun {
        recorded: read_dir(&dir)?,
        usage,
        all_clean: pipeline.all_clean() && !restarted,
        mcap_path: env.setup.mcap_path.clone(),
    })
}
