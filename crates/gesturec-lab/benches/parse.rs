//! Parsing throughput: a 1,000,000-token `.gest` script through lexer and parser.
//! Run: `cargo bench --bench parse`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn script(tokens: usize) -> String {
    // A realistic mix: moves, for-each with a branch, repeat loops with counts.
    let unit = "loop palm (0.42, 0.10)\n  branch pinch 0.04\n    point @cube_small point @box\n  end\nend\nloop point @a point (0.6, -0.2) end ten three yes\npoint (0.1, 0.2, 0.3) -> (0, 0.1, -1) point @b\n";
    let per_unit = gesturec::language::lexer::lex(unit)
        .map(|t| t.len())
        .unwrap_or(1);
    unit.repeat(tokens.div_ceil(per_unit))
}

fn bench(c: &mut Criterion) {
    let src = script(1_000_000);
    let n = gesturec::language::lexer::lex(&src)
        .map(|t| t.len())
        .unwrap_or(0);
    let mut g = c.benchmark_group("parse");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("lex_1M_tokens", |b| {
        b.iter(|| gesturec::language::lexer::lex(&src).map(|t| t.len()))
    });
    let toks = gesturec::language::lexer::lex(&src).unwrap_or_default();
    g.bench_function("parse_1M_tokens", |b| {
        b.iter(|| gesturec::parse_tokens(toks.iter().cloned()).map(|p| p.body.len()))
    });
    g.bench_function("lex_and_parse_1M_tokens", |b| {
        b.iter(|| gesturec::parse_script(&src).map(|p| p.body.len()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
