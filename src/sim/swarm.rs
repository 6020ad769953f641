//! The UAVs of one episode: who entered, who still flies, what each did, and the
//! collisions seen so far. One typed [`UavKey`] names a UAV everywhere below the SUMO id.

use std::collections::{HashMap, HashSet};

use bridge::{Collision, VehicleState};
use channel::UavRadio;

pub use agents::UavKey;

/// One controlled UAV over its episode.
#[derive(Debug)]
pub struct Uav {
    /// Its key.
    pub key: UavKey,
    /// SUMO vehicle id.
    pub id: String,
    /// Index of its current target speed in the scenario's speed levels.
    pub level: usize,
    /// skylane commands it (false: SUMO's own models drive it).
    pub controlled: bool,
    /// Lane changes SUMO was asked to carry out.
    pub lane_change_requests: u32,
    /// Decision steps it took part in.
    pub steps: u32,
    /// Still inside SUMO's network (not arrived, not removed by a collision).
    pub in_network: bool,
    /// State read after the latest step; `None` once it left.
    pub state: Option<VehicleState>,
    /// State read after the step before, which the latest decision saw.
    pub previous_state: Option<VehicleState>,
    /// Radio after the latest association; `None` once it left.
    pub radio: Option<UavRadio>,
    /// Altitude in the latest observation, for the next one's vertical speed.
    pub observed_z: Option<f64>,
    /// Set by the safety shield: this step's SLOWER brakes to the lowest level.
    pub brake: bool,
}

/// The UAVs of one episode and the collisions seen so far.
#[derive(Debug, Default)]
pub struct Swarm {
    /// Every UAV that entered; a UAV's key is its index.
    uavs: Vec<Uav>,
    /// Key by SUMO id.
    key_of: HashMap<String, UavKey>,
    /// Collider-victim pairs already counted (SUMO repeats events under `warn`).
    seen_collisions: HashSet<(String, String)>,
    /// UAVs that collided during the current step.
    collided_now: HashSet<String>,
    /// Collision events in the episode.
    collisions: usize,
    /// UAVs that collided in the episode.
    collided_total: usize,
    /// Each generated UAV's desired speed (m/s), which caps its commanded speed.
    desired_mps: HashMap<String, f64>,
}

impl Swarm {
    /// An empty swarm whose UAVs, when they enter, fly at most their desired speed
    /// `desired_mps` (by SUMO id; none for a demand file's UAVs).
    pub fn with_desired_speeds(desired_mps: HashMap<String, f64>) -> Swarm {
        Swarm {
            desired_mps,
            ..Swarm::default()
        }
    }

    /// The desired speed of UAV `id` (m/s), if the demand gave it one.
    pub fn desired_speed(&self, id: &str) -> Option<f64> {
        self.desired_mps.get(id).copied()
    }

    /// Adds a UAV that just entered, flying at speed level `level`, commanded by skylane
    /// when `controlled`.
    pub fn admit(&mut self, id: &str, level: usize, controlled: bool) -> UavKey {
        let key = UavKey(self.uavs.len() as u32);
        self.uavs.push(Uav {
            key,
            id: id.to_string(),
            level,
            controlled,
            lane_change_requests: 0,
            steps: 0,
            in_network: true,
            state: None,
            previous_state: None,
            radio: None,
            observed_z: None,
            brake: false,
        });
        self.key_of.insert(id.to_string(), key);
        key
    }

    /// The key of a controlled UAV by SUMO id; `None` for other vehicles.
    pub fn key_of(&self, id: &str) -> Option<UavKey> {
        self.key_of.get(id).copied()
    }

    /// The UAV with this key.
    pub fn get(&self, key: UavKey) -> &Uav {
        &self.uavs[key.0 as usize]
    }

    /// The UAV with this key, mutably.
    pub fn get_mut(&mut self, key: UavKey) -> &mut Uav {
        &mut self.uavs[key.0 as usize]
    }

    /// Every UAV that entered, in order of entry.
    pub fn all(&self) -> &[Uav] {
        &self.uavs
    }

    /// Keys of the UAVs with a state, in order of entry: those that decide this step.
    pub fn flying(&self) -> Vec<UavKey> {
        self.uavs
            .iter()
            .filter(|uav| uav.state.is_some())
            .map(|uav| uav.key)
            .collect()
    }

    /// Ids of the UAVs still in SUMO's network, whose state is read after each step.
    pub fn ids_in_network(&self) -> impl Iterator<Item = &str> {
        self.uavs
            .iter()
            .filter(|uav| uav.in_network)
            .map(|uav| uav.id.as_str())
    }

    /// Marks a vehicle that reached its destination; other vehicles are ignored.
    pub fn arrived(&mut self, id: &str) {
        if let Some(key) = self.key_of(id) {
            self.get_mut(key).in_network = false;
        }
    }

    /// Counts a collision event once and returns the controlled UAVs it newly took out of
    /// the network this step, with whether each was still in it (so `warn` must remove it).
    pub fn collided(&mut self, collision: &Collision) -> Vec<(String, bool)> {
        let pair = (collision.collider.clone(), collision.victim.clone());
        if !self.seen_collisions.insert(pair) {
            return Vec::new();
        }
        self.collisions += 1;
        let mut removed = Vec::new();
        for id in [&collision.collider, &collision.victim] {
            let Some(key) = self.key_of(id) else { continue };
            if !self.collided_now.insert(id.clone()) {
                continue;
            }
            let uav = self.get_mut(key);
            removed.push((id.clone(), uav.in_network));
            uav.in_network = false;
        }
        removed
    }

    /// Forgets which UAVs collided, before a new step.
    pub fn begin_step(&mut self) {
        self.collided_now.clear();
    }

    /// Whether this UAV collided during the current step.
    pub fn collided_this_step(&self, id: &str) -> bool {
        self.collided_now.contains(id)
    }

    /// Counts the current step's collided UAVs into the episode total.
    pub fn count_step_collisions(&mut self) {
        self.collided_total += self.collided_now.len();
    }

    /// Whether any UAV collided during the current step.
    pub fn any_collided_this_step(&self) -> bool {
        !self.collided_now.is_empty()
    }

    /// Replaces every UAV's state with this step's reads; UAVs not read have left.
    pub fn attach_states(&mut self, states: Vec<VehicleState>) {
        for uav in &mut self.uavs {
            uav.previous_state = uav.state.take();
        }
        for state in states {
            if let Some(key) = self.key_of(&state.id) {
                self.get_mut(key).state = Some(state);
            }
        }
    }

    /// Stores this step's association; UAVs without an entry are in no cell.
    pub fn attach_radio(&mut self, radio: Vec<UavRadio>) {
        let mut by_key: HashMap<UavKey, UavRadio> = radio.into_iter().map(|r| (r.key, r)).collect();
        for uav in &mut self.uavs {
            uav.radio = by_key.remove(&uav.key);
        }
    }

    /// Keeps each UAV's altitude as observed now (none for those not observed).
    pub fn remember_altitudes(&mut self, observed: &[agents::UavObservation]) {
        for uav in &mut self.uavs {
            uav.observed_z = None;
        }
        for seen in observed {
            self.get_mut(seen.key).observed_z = Some(seen.z);
        }
    }

    /// UAVs that entered.
    pub fn len(&self) -> usize {
        self.uavs.len()
    }

    /// Whether no UAV entered.
    pub fn is_empty(&self) -> bool {
        self.uavs.is_empty()
    }

    /// Collision events so far.
    pub fn collisions(&self) -> usize {
        self.collisions
    }

    /// UAVs that collided so far.
    pub fn collided_total(&self) -> usize {
        self.collided_total
    }

    /// Lane changes requested over the episode.
    pub fn lane_change_requests(&self) -> u32 {
        self.uavs.iter().map(|uav| uav.lane_change_requests).sum()
    }
}
