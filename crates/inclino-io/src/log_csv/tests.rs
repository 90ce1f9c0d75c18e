//! The reader against logs good and bad.
use super::*;

fn reader(text: &str) -> Result<LogReader, LogError> {
    LogReader::from_reader("mem.csv", std::io::Cursor::new(text.as_bytes().to_vec()))
}

#[test]
fn reads_canonical_rows_with_and_without_truth() {
    let text = format!(
        "{CANONICAL_HEADER}\n0.0,0.1,0.2,0.3,0.0,0.0,9.81,1,0,0,0\n0.0035,0,0,0,0,0,9.81,NaN,NaN,NaN,NaN\n\n"
    );
    let rows: Vec<_> = reader(&text).unwrap().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0].gyro, Vector3::new(0.1, 0.2, 0.3));
    assert_eq!(rows[0].line, 2);
    assert!(rows[0].truth.is_some());
    assert!(rows[1].truth.is_none());
    assert_eq!(rows[1].index, 1);
}

#[test]
fn errors_name_the_column_and_the_line() {
    let e = reader("t_s,gx_rad_s,gy_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n")
        .err()
        .unwrap();
    assert!(e.to_string().contains("missing column `gz_rad_s`"), "{e}");
    let mut r = reader("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0,0,0,9.8\n0.1,0,x1,0,0,0,9.8\n").unwrap();
    assert!(r.next().unwrap().is_ok());
    let e = r.next().unwrap().err().unwrap().to_string();
    assert!(
        e.contains("mem.csv:3") && e.contains("`gy_rad_s`") && e.contains("`x1`"),
        "{e}"
    );
    assert!(r.next().is_none());
    let e = reader("").err().unwrap();
    assert!(matches!(e, LogError::Empty { .. }), "{e}");
    for (sep, shown) in [(";", "`;`"), ("\t", "`\\t`")] {
        let header = [
            "t_s", "gx_rad_s", "gy_rad_s", "gz_rad_s", "ax_m_s2", "ay_m_s2", "az_m_s2",
        ];
        let e = reader(&format!(
            "{}\n0{sep}0{sep}0{sep}0{sep}0{sep}0{sep}9.8\n",
            header.join(sep)
        ))
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains(&format!("separated by {shown}, not `,`")), "{e}");
    }
    let mut r = reader("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0\n").unwrap();
    assert!(matches!(
        r.next(),
        Some(Err(LogError::FieldCount { line: 2, .. }))
    ));
}

#[test]
fn read_ahead_gives_the_same_rows_and_the_same_error() {
    let mut text = format!("{CANONICAL_HEADER}\n");
    for i in 0..10_000 {
        text += &format!("{},{i},0,0,0,0,9.8,1,0,0,0\n", i as f64 * 0.01);
    }
    text += "x,0,0,0,0,0,0,1,0,0,0\n";
    let direct: Vec<String> = reader(&text).unwrap().map(|r| format!("{r:?}")).collect();
    let ahead: Vec<String> = reader(&text)
        .unwrap()
        .read_ahead(333)
        .map(|r| format!("{r:?}"))
        .collect();
    assert_eq!(direct.len(), 10_001);
    assert_eq!(direct, ahead);
}

#[test]
fn quoted_fields_crlf_and_blank_lines_are_accepted() {
    let r = reader(
        "\"t_s\",\"gx_rad_s\",gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\r\n\r\n\"0.5\", \"1\" ,2,3,4,5,6\r\n\n0.6,1,2,3,4,5,-6.5e-1\r\n",
    )
    .unwrap();
    let rows: Vec<_> = r.collect::<Result<_, _>>().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0].t_s, rows[0].gyro.x, rows[0].line), (0.5, 1.0, 3));
    assert_eq!((rows[1].accel.z, rows[1].line), (-0.65, 5));
}

#[test]
fn a_line_without_breaks_is_refused_with_its_place() {
    let mut text = format!("{CANONICAL_HEADER}\n0,0,0,0,0,0,9.8,1,0,0,0\n");
    text.extend(std::iter::repeat_n('x', MAX_LINE_BYTES + 10));
    let rows: Vec<_> = reader(&text).unwrap().collect();
    assert_eq!(rows.len(), 2);
    assert!(rows[0].is_ok());
    let e = rows[1].as_ref().unwrap_err().to_string();
    assert!(e.contains(":3: line longer than"), "{e}");
}

#[test]
fn spaces_around_fields_and_names_are_accepted() {
    let r =
        reader("t_s, gx_rad_s ,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n 0.5 , 1 ,2,3,4,5, 6\n")
            .unwrap();
    let rows: Vec<_> = r.collect::<Result<_, _>>().unwrap();
    assert_eq!(rows[0].t_s, 0.5);
    assert_eq!(rows[0].gyro.x, 1.0);
    assert_eq!(rows[0].accel.z, 6.0);
}

#[test]
fn raw_columns_are_recognised() {
    let r = reader("t_s,gx_raw,gy_raw,gz_raw,ax_raw,ay_raw,az_raw\n0,1,2,3,4,5,6\n").unwrap();
    assert_eq!(r.units(), LogUnits::Raw);
    assert!(!r.has_truth());
}

proptest::proptest! {
    /// The one-pass fast path (plain decimals) and the general path (here forced by a space
    /// before every field) read the same rows to the same bits, truth and speed included (an
    /// empty speed too).
    #[test]
    fn fast_and_general_paths_agree(
        rows in proptest::collection::vec(
            (0u32..1_000_000, proptest::array::uniform6(-200_000i32..200_000), 0u32..4000),
            1..40,
        ),
        long in proptest::collection::vec((-1e3f64..1e3, 0u8..3), 6),
    ) {
        let header = format!("{CANONICAL_HEADER},speed_m_s");
        let mut plain = format!("{header}\n");
        let mut spaced = format!("{header}\n");
        for (t, s, v) in &rows {
            // Short decimals (the exact fast path), shortest round-trip forms of up to 17
            // digits and exponents (the general number parser inside the fast path).
            let sensor = |i: usize, x: i32| match long[i] {
                (_, 0) => format!("{:.4}", f64::from(x) * 1e-4),
                (y, 1) => format!("{}", y + f64::from(x) * 1e-9),
                (y, _) => format!("{:e}", y * f64::from(x)),
            };
            let fields: Vec<String> = [format!("{}.{:06}", t / 1000, t % 1000)]
                .into_iter()
                .chain(s.iter().enumerate().map(|(i, x)| sensor(i, *x)))
                .chain(["0.6".into(), "0".into(), "-0.8".into(), "0".into()])
                // (Now and then no speed on the row: an empty field.)
                .chain([if v % 7 == 0 { String::new() } else { format!("{}.{:02}", v / 100, v % 100) }])
                .collect();
            plain += &(fields.join(",") + "\n");
            spaced += &(fields.join(", ") + "\r\n");
        }
        let a: Vec<LogRecord> = reader(&plain).unwrap().collect::<Result<_, _>>().unwrap();
        let b: Vec<LogRecord> = reader(&spaced).unwrap().collect::<Result<_, _>>().unwrap();
        proptest::prop_assert_eq!(a.len(), rows.len());
        proptest::prop_assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
fn garbage_never_panics() {
    use proptest::prelude::*;
    proptest!(|(body in proptest::collection::vec(any::<u8>(), 0..400))| {
        let mut text = format!("{CANONICAL_HEADER}\n").into_bytes();
        text.extend(body);
        if let Ok(r) = LogReader::from_reader("fuzz.csv", std::io::Cursor::new(text)) {
            for row in r { let _ = row; }
        }
    });
}

#[test]
fn the_temperature_column_is_read_where_there_is_one() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.csv");
    std::fs::write(
        &p,
        format!("{CANONICAL_HEADER},temp_c\n0,0,0,0,0,0,9.81,1,0,0,0,24.5\n0.01,0,0,0,0,0,9.81,1,0,0,0,NaN\n"),
    )
    .unwrap();
    let r = LogReader::open(&p).unwrap();
    assert!(r.has_temperature());
    let rows: Vec<LogRecord> = r.map(Result::unwrap).collect();
    assert_eq!(rows[0].temp_c, Some(24.5));
    assert!(rows[1].temp_c.unwrap().is_nan());
    let q = dir.path().join("q.csv");
    std::fs::write(
        &q,
        format!("{CANONICAL_HEADER}\n0,0,0,0,0,0,9.81,1,0,0,0\n"),
    )
    .unwrap();
    let r = LogReader::open(&q).unwrap();
    assert!(!r.has_temperature());
    assert_eq!(r.map(Result::unwrap).next().unwrap().temp_c, None);
}

#[test]
fn an_empty_field_of_an_optional_column_is_not_known_on_that_row() {
    // A speed at 10 Hz merged into a 100 Hz log: the rows between its values are empty there.
    let text = format!(
        "{CANONICAL_HEADER},speed_m_s,temp_c\n\
         0,0,0,0,0,0,9.81,1,0,0,0,12.5,24\n\
         0.01,0,0,0,0,0,9.81,1,0,0,0,,\n\
         0.02,0,0,0,0,0,9.81,,,,,\"\", \n\
         0.03,0,0,0,0,0,9.81,1,0,0,0,12.6,24\n"
    );
    let rows: Vec<_> = reader(&text).unwrap().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[0].speed_m_s, Some(12.5));
    assert!(rows[1].speed_m_s.unwrap().is_nan() && rows[1].temp_c.unwrap().is_nan());
    assert!(rows[1].truth.is_some());
    assert!(rows[2].truth.is_none() && rows[2].speed_m_s.unwrap().is_nan());
    assert_eq!(rows[3].speed_m_s, Some(12.6));
    // A truth only partly empty is an error, and so is an empty sensor field: those the log
    // must have on every row.
    let partial = format!("{CANONICAL_HEADER}\n0,0,0,0,0,0,9.81,1,,0,0\n");
    let e = reader(&partial).unwrap().next().unwrap().err().unwrap();
    assert!(matches!(e, LogError::PartialTruth { line: 2, .. }), "{e}");
    let sensor = format!("{CANONICAL_HEADER}\n0,0,,0,0,0,9.81,1,0,0,0\n");
    let e = reader(&sensor)
        .unwrap()
        .next()
        .unwrap()
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("mem.csv:2") && e.contains("`gy_rad_s`"), "{e}");
}
