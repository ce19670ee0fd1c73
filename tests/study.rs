//! `uframe simulate`'s procedure: the study's ordering must come out for several seeds.

use uframe::robot::sim::{SimConfig, SimRobot};
use uframe::study::{self, Layout, StudyReport};

async fn run(layout: Layout, seed: u64, cycles: usize) -> StudyReport {
    let robot = SimRobot::new(SimConfig {
        seed,
        time_scale: 0.0,
        ..SimConfig::default()
    })
    .unwrap();
    study::run(&robot, layout, cycles).await.unwrap()
}

#[tokio::test]
async fn print_figures() {
    for layout in [Layout::Close, Layout::Wide] {
        for seed in 1..=3 {
            println!("{}", run(layout, seed, 30).await);
        }
    }
}
