//! Runs fuzz inputs through the target functions without libFuzzer (any toolchain):
//! `cargo run --release --example replay -- <target> <file-or-dir>...`.
use std::path::Path;

fn run(target: &str, data: &[u8]) {
    match target {
        "model_blob" => shm_fuzz::model_blob(data),
        "checkpoint" => shm_fuzz::checkpoint_blob(data),
        "belief_rocksample" => shm_fuzz::belief_rocksample(data),
        "belief_cuprite" => shm_fuzz::belief_cuprite(data),
        "plan_step" => shm_fuzz::plan_step(data),
        "shard_file" => shm_fuzz::shard_file(data),
        t => panic!("unknown target {t}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (target, paths) = args
        .split_first()
        .expect("usage: replay <target> <file-or-dir>...");
    let mut n = 0usize;
    for p in paths {
        let p = Path::new(p);
        let files: Vec<_> = if p.is_dir() {
            let mut v: Vec<_> = std::fs::read_dir(p)
                .unwrap()
                .map(|e| e.unwrap().path())
                .collect();
            v.sort();
            v
        } else {
            vec![p.to_path_buf()]
        };
        for f in files {
            run(target, &std::fs::read(&f).unwrap());
            n += 1;
        }
    }
    println!("{target}: {n} inputs replayed, no failure");
}
