//! The step loop allocates nothing in steady state (a counting global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use traffic_sim::{EgoEpisode, FlowConfig, ScenarioConfig, SimConfig};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steady_state_steps_and_resets_do_not_allocate() {
    let cfg = SimConfig {
        flow: FlowConfig {
            rate: 0.20,
            ..FlowConfig::default()
        },
        ..SimConfig::default()
    };
    let mut ep = EgoEpisode::new(cfg, ScenarioConfig::default(), 9).unwrap();
    let run = |ep: &mut EgoEpisode, steps: usize| {
        let mut sum = 0.0;
        for k in 0..steps {
            let n = ep.neighbours().unwrap();
            sum += n.own.leader.gap + n.left.map_or(0.0, |l| l.leader.gap + l.follower.gap);
            let lane = ep.ego().unwrap().lane;
            let a = if n.own.leader.gap < 20.0 { -2.0 } else { 0.5 };
            if ep
                .step(a, (k % 200 == 100).then_some(1 - lane))
                .unwrap()
                .is_over()
            {
                ep.reset(k as u64).unwrap();
            }
        }
        sum
    };
    run(&mut ep, 5_000);
    let before = ALLOCS.load(Ordering::Relaxed);
    let s = run(&mut ep, 20_000);
    let after = ALLOCS.load(Ordering::Relaxed);
    assert!(s.is_finite());
    assert_eq!(
        after - before,
        0,
        "allocations in 20,000 steady-state steps"
    );
}
