//! Print the evaluation benchmarks as JSON lines.
fn main() {
    let results = [
        isac_eval::bench::bench_score(1000, 3, 5, 1),
        isac_eval::bench::bench_sign_flip(20, 2),
        isac_eval::bench::bench_campaign(10, 3),
    ];
    for r in results {
        println!("{}", serde_json::to_string(&r).unwrap_or_default());
    }
}
