use rand::SeedableRng;
use soccer_sim::vision::{self, TeamNames, VisionParams};
use soccer_sim::{ServerParams, Side, Vec2, World};
fn main() {
    let mut world = World::new(ServerParams::noiseless(), rand_pcg::Pcg64Mcg::seed_from_u64(1)).unwrap();
    let me = world.add_player(Side::Left, 1, Vec2::new(-10.0, 0.0), 0.0).unwrap();
    world.add_player(Side::Right, 1, Vec2::new(5.0, 2.0), 180.0).unwrap();
    world.move_ball(Vec2::new(-2.0, 1.0), Vec2::ZERO).unwrap();
    world.set_time(7);
    let mut sight_rng = rand_pcg::Pcg64Mcg::seed_from_u64(2);
    let see = vision::see(&world, me, &VisionParams::default(), &mut sight_rng).unwrap();
    println!("{}", see.to_text(&TeamNames::new("L", "R")));
}
