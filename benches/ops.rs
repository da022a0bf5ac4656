//! The operation language: parsing 10,000 generated statements, and Table 3 end to end (parse, execute
//! on the sample library, write the final scene as VRML97).

mod common;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn generated(n: usize) -> String {
    let forms = [
        "INSERT model{k} TO Scene{k} PARENT room WHEN [6, 12] SAVE AS S{k}",
        "EDIT bed{k} POSITION (0, 0.1, {k}) SIZE (1, 1, 1) ORIENTATION (1, 0, 0, 1.5) OF S{k}",
        "USE walk{k} TO S{k}.Andy MAP a.r_hipXOI TO b.r_hipXOI, a.l_hipXOI TO b.l_hipXOI WHEN (1s, 2.5s)",
        "CHANGE SPEED S{k}.ball.rolling BY 2",
        "JOIN kick{k} WITH S{k}.dog.wagging WHEN (50, 60) SAVE AS K{k}.kw",
        "QUERY MODEL WHERE category = 'animal' AND size < 1.5 LIMIT 20",
        "RETARGET K{k}.dog.kw TO ball (0.1, 0.3, 0) KEEP fl_elbow BELOW 0.4",
    ];
    (0..n).map(|k| forms[k % forms.len()].replace("{k}", &k.to_string()) + "\n").collect()
}

fn ops(c: &mut Criterion) {
    let text = generated(10_000);
    assert_eq!(animdb::ops::parse_script(&text).unwrap().len(), 10_000);
    let mut g = c.benchmark_group("ops_parse");
    g.throughput(Throughput::Elements(10_000));
    g.bench_function("10k_statements", |b| b.iter(|| animdb::ops::parse_script(black_box(&text)).unwrap()));
    g.finish();

    let Some(table3) = common::table3_script() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let store = common::sample_store(&dir);
    let run = || {
        let stmts = animdb::ops::parse_script(&table3).unwrap();
        let mut s = animdb::ops::session::Session::new(&store);
        for st in &stmts {
            s.execute(&st.statement).unwrap();
        }
        match s.get("Maggie_kickingDog_rollingBall") {
            Some(animdb::ops::session::Value::Graph(g)) => animdb::ops::generate::vrml(g),
            _ => panic!("no final scene"),
        }
    };
    run();
    let mut g = c.benchmark_group("table3");
    g.sample_size(10);
    g.bench_function("parse_execute_write", |b| b.iter(run));
    g.finish();
}

criterion_group!(benches, ops);
criterion_main!(benches);
