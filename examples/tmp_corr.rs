fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let ctx = voronet::paper::PaperContext::new("/tmp/ex".into(), 1, quick, false);
    let mut r = voronet::paper::Report::default();
    let t = std::time::Instant::now();
    voronet::paper::correlation::projected(&ctx, &mut r).unwrap();
    eprintln!("projected {:.1}s", t.elapsed().as_secs_f64());
    voronet::paper::correlation::angular_2mrs(&ctx, &mut r).unwrap();
    eprintln!("total {:.1}s", t.elapsed().as_secs_f64());
    println!("{}", r.markdown);
}
