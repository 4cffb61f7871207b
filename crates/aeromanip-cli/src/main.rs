fn main() { println!("aeromanip"); }
