use super::channels::{parse_spec, ChannelError, Selection};
use super::*;

#[test]
fn specs_parse_names_ranges_and_continuations() {
    let items = parse_spec("omega, V:1-39,delta:30,31,p_branch:16-19,16-17-2,theta").unwrap();
    let got: Vec<(&str, &Selection)> = items.iter().map(|i| (i.channel, &i.selection)).collect();
    assert_eq!(
        got,
        vec![
            ("omega", &Selection::All),
            ("V", &Selection::Buses(vec![(1, 39)])),
            ("delta", &Selection::Buses(vec![(30, 30), (31, 31)])),
            (
                "p_branch",
                &Selection::Branches(vec![(16, 19, None), (16, 17, Some("2".into()))])
            ),
            ("theta", &Selection::All),
        ]
    );
    let d = parse_spec("default").unwrap();
    let names: Vec<&str> = d.iter().map(|i| i.channel).collect();
    assert_eq!(names, ["delta", "omega", "efd", "pm", "V"]);
}

#[test]
fn load_channels_parse_with_bus_selections() {
    let items = parse_spec("load_p:4,7-8,load_q").unwrap();
    let got: Vec<(&str, &Selection)> = items.iter().map(|i| (i.channel, &i.selection)).collect();
    assert_eq!(
        got,
        vec![
            ("load_p", &Selection::Buses(vec![(4, 4), (7, 8)])),
            ("load_q", &Selection::All),
        ]
    );
    assert_eq!(
        parse_spec("load_p:4-5-1").unwrap_err().to_string(),
        "channel `load_p`: bad selection `4-5-1`: expected BUS or LOW-HIGH"
    );
    assert!(matches!(parse_spec("load_s"), Err(ChannelError::Unknown(n)) if n == "load_s"));
}

#[test]
fn bad_specs_say_what_is_wrong() {
    let e = parse_spec("omega,speed").unwrap_err();
    assert!(
        matches!(&e, ChannelError::Unknown(n) if n == "speed"),
        "{e}"
    );
    assert!(e.to_string().starts_with("unknown channel `speed`"));
    let e = parse_spec("V:5-1").unwrap_err().to_string();
    assert_eq!(e, "channel `V`: bad selection `5-1`: a range is LOW-HIGH");
    let e = parse_spec("V:x").unwrap_err().to_string();
    assert_eq!(e, "channel `V`: bad selection `x`: expected a bus number");
    let e = parse_spec("p_branch:16").unwrap_err().to_string();
    assert_eq!(
        e,
        "channel `p_branch`: bad selection `16`: a branch is FROM-TO or FROM-TO-CKT"
    );
    assert!(matches!(
        parse_spec("omega,30"),
        Err(ChannelError::Selection { .. })
    ));
    assert!(matches!(parse_spec("12"), Err(ChannelError::Unknown(_))));
    assert!(matches!(parse_spec(" , "), Err(ChannelError::Empty(_))));
    assert!(matches!(
        parse_spec("default:3"),
        Err(ChannelError::Selection { .. })
    ));
}

#[test]
fn strides_come_from_multiples_of_the_step() {
    assert_eq!(Stride::from_dt(0.05, 1.0 / 120.0).unwrap().every, 6);
    assert_eq!(Stride::from_dt(1.0 / 120.0, 1.0 / 120.0).unwrap().every, 1);
    assert!(Stride::from_dt(0.01, 1.0 / 120.0).is_err());
    assert!(Stride::from_dt(0.0, 1.0 / 120.0).is_err());
    assert!(Stride::from_dt(f64::NAN, 1.0 / 120.0).is_err());
}

#[test]
fn csv_rows_read_back_exactly() {
    let names = vec!["a".to_string(), "b".to_string()];
    let mut sink = CsvSink::new(Vec::new());
    sink.begin(&names).unwrap();
    let rows = [
        (0.0, [1.0, -0.0]),
        (1.0 / 120.0, [std::f64::consts::PI, 1e-300]),
        (0.1 + 0.2, [f64::MAX, 123456.789e10]),
    ];
    for (t, v) in &rows {
        sink.row(*t, v).unwrap();
    }
    sink.finish().unwrap();
    let text = String::from_utf8(sink.into_inner()).unwrap();
    let back = Trajectory::parse_csv(&text, std::path::Path::new("x")).unwrap();
    assert_eq!(back.names, names);
    for (r, (t, v)) in rows.iter().enumerate() {
        assert_eq!(back.t[r].to_bits(), t.to_bits());
        assert_eq!(back.values[2 * r].to_bits(), v[0].to_bits());
        assert_eq!(back.values[2 * r + 1].to_bits(), v[1].to_bits());
    }
}

#[test]
fn f32_csv_rows_read_back_as_the_values_rounded_to_f32() {
    let mut sink = CsvSink::new(Vec::new()).with_precision(Precision::F32);
    sink.begin(&["a".to_string(), "b".to_string()]).unwrap();
    let rows = [
        (1.0 / 120.0, [std::f64::consts::PI, 1.0 / 3.0]),
        (0.1 + 0.2, [-1e-30, 0.999_876_543_21]),
    ];
    for (t, v) in &rows {
        sink.row(*t, v).unwrap();
    }
    sink.finish().unwrap();
    let text = String::from_utf8(sink.into_inner()).unwrap();
    let lines: Vec<&str> = text.lines().skip(1).collect();
    for ((t, v), line) in rows.iter().zip(&lines) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(
            cells[0].parse::<f64>().unwrap().to_bits(),
            t.to_bits(),
            "t stays f64"
        );
        for (cell, x) in cells[1..].iter().zip(v) {
            assert_eq!(
                cell.parse::<f32>().unwrap().to_bits(),
                (*x as f32).to_bits()
            );
            assert!(cell.len() <= 15, "{cell}: the shortest form of the f32");
        }
    }
}

#[test]
fn decimated_copies_stay_bounded() {
    let mut d = Decimated::new(&["V_"], 10);
    d.begin(&["omega_1".into(), "V_1".into()]).unwrap();
    for k in 0..10_000 {
        d.row(k as f64, &[0.0, k as f64]).unwrap();
    }
    assert!(d.traj.len() < 20 && d.traj.len() >= 10, "{}", d.traj.len());
    assert_eq!(d.traj.names, ["V_1"]);
    assert_eq!(d.traj.t[0], 0.0);
    assert!(d.traj.t.windows(2).all(|w| w[1] > w[0]));
}

/// A sink that fails after `ok` rows.
struct Failing {
    ok: usize,
    rows: Vec<f64>,
}

impl Sink for Failing {
    fn begin(&mut self, _: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, t: f64, _: &[f64]) -> std::io::Result<()> {
        if self.rows.len() == self.ok {
            return Err(std::io::Error::other("disk full"));
        }
        self.rows.push(t);
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn threaded_sinks_write_the_same_bytes_and_report_errors() {
    let names: Vec<String> = (0..50).map(|c| format!("c{c}")).collect();
    let rows: Vec<Vec<f64>> = (0..3000)
        .map(|k| (0..51).map(|c| (k * 51 + c) as f64 / 7.0).collect())
        .collect();
    let mut direct = CsvSink::new(Vec::new());
    direct.begin(&names).unwrap();
    for r in &rows {
        direct.row(r[0], &r[1..]).unwrap();
    }
    direct.finish().unwrap();
    // The threaded copy writes into a file (its sink must be 'static).
    let path = std::env::temp_dir().join(format!("gs-threaded-{}.csv", std::process::id()));
    let file = std::fs::File::create(&path).unwrap();
    let mut t = Threaded::new(Box::new(CsvSink::new(file))).unwrap();
    t.begin(&names).unwrap();
    for r in &rows {
        t.row(r[0], &r[1..]).unwrap();
    }
    t.finish().unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), direct.into_inner());
    std::fs::remove_file(&path).ok();
    // An error of the inner sink comes back, at a later row or at finish.
    let mut t = Threaded::new(Box::new(Failing {
        ok: 10,
        rows: Vec::new(),
    }))
    .unwrap();
    t.begin(&names).unwrap();
    let mut err = None;
    for r in &rows {
        if let Err(e) = t.row(r[0], &r[1..]) {
            err = Some(e);
            break;
        }
    }
    let err = match err {
        Some(e) => e,
        None => t.finish().unwrap_err(),
    };
    assert_eq!(err.to_string(), "disk full");
}
