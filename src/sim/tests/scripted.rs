//! A scripted [`TrafficSim`] for unit tests of single pipeline stages: vehicles depart,
//! collide and arrive at scripted times and move at their commanded speed along straight
//! lanes, and every command the pipeline sends is logged. It is no model of traffic; the
//! end-to-end tests run real SUMO.

use std::collections::BTreeMap;

use bridge::{
    Backend, Collision, LaneChangeMode, Leader, SimError, SpeedMode, StepEvents, TrafficSim,
    TypeLimits, VehicleState,
};

/// A vehicle as the script places it.
#[derive(Clone, Debug, PartialEq)]
pub struct Departure {
    /// SUMO id.
    pub id: String,
    /// vType id.
    pub vtype: String,
    /// Front-bumper position along the lane (m).
    pub x: f64,
    /// Lane index.
    pub lane: i32,
    /// Speed (m/s).
    pub speed: f64,
}

/// A scripted event, at a simulation time.
#[derive(Clone, Debug)]
enum Event {
    Depart(Departure),
    Collide { collider: String, victim: String },
    Arrive(String),
}

/// What the pipeline told the simulation, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// `set_speed`.
    Speed(String, f64),
    /// `set_speed_mode`.
    SpeedMode(String, SpeedMode),
    /// `set_lane_change_mode`.
    LaneChangeMode(String, LaneChangeMode),
    /// `change_lane`.
    ChangeLane(String, i32),
    /// `remove`.
    Remove(String),
    /// `set_max_speed`.
    MaxSpeed(String, f64),
}

/// The scripted simulation.
#[derive(Debug)]
pub struct ScriptedSim {
    step_s: f64,
    lanes: i32,
    /// Events by the SUMO step (1, 2, ...) they happen on.
    script: Vec<(u64, Event)>,
    /// Whether a collision keeps being reported on every later step (SUMO's `warn`).
    repeat_collisions: bool,
    step: u64,
    vehicles: BTreeMap<String, Departure>,
    departed: Vec<String>,
    arrived: Vec<String>,
    collided: Vec<(String, String)>,
    /// Every command since the last start.
    pub commands: Vec<Command>,
}

impl ScriptedSim {
    /// An empty script on a road of `lanes` lanes, stepped every `step_s` seconds.
    pub fn new(step_s: f64, lanes: i32) -> ScriptedSim {
        ScriptedSim {
            step_s,
            lanes,
            script: Vec::new(),
            repeat_collisions: false,
            step: 0,
            vehicles: BTreeMap::new(),
            departed: Vec::new(),
            arrived: Vec::new(),
            collided: Vec::new(),
            commands: Vec::new(),
        }
    }

    /// A vehicle of type `vtype` entering on SUMO step `step` (1 is the first).
    pub fn depart(
        mut self,
        step: u64,
        id: &str,
        vtype: &str,
        x: f64,
        lane: i32,
        speed: f64,
    ) -> Self {
        let departure = Departure {
            id: id.into(),
            vtype: vtype.into(),
            x,
            lane,
            speed,
        };
        self.script.push((step, Event::Depart(departure)));
        self
    }

    /// `collider` running into `victim` on SUMO step `step`.
    pub fn collide(mut self, step: u64, collider: &str, victim: &str) -> Self {
        let event = Event::Collide {
            collider: collider.into(),
            victim: victim.into(),
        };
        self.script.push((step, event));
        self
    }

    /// `id` reaching its destination on SUMO step `step`.
    pub fn arrive(mut self, step: u64, id: &str) -> Self {
        self.script.push((step, Event::Arrive(id.into())));
        self
    }

    /// Keeps colliding vehicles in the network and reports every collision again on every
    /// later step, as SUMO's `warn` action does (by default they are removed, as `remove`
    /// does).
    pub fn repeating_collisions(mut self) -> Self {
        self.repeat_collisions = true;
        self
    }

    /// The ids `remove` was called for, in order.
    pub fn removed(&self) -> Vec<&str> {
        self.commands
            .iter()
            .filter_map(|command| match command {
                Command::Remove(id) => Some(id.as_str()),
                _ => None,
            })
            .collect()
    }

    fn happen(&mut self, event: Event, events: &mut StepEvents) {
        match event {
            Event::Depart(departure) => {
                self.departed.push(departure.id.clone());
                self.vehicles.insert(departure.id.clone(), departure);
            }
            Event::Arrive(id) => {
                if self.vehicles.remove(&id).is_some() {
                    self.arrived.push(id);
                }
            }
            Event::Collide { collider, victim } => {
                self.report(&collider, &victim, events);
                // SUMO's `remove` takes the pair out on the step; under `warn` they stay.
                if !self.repeat_collisions {
                    self.vehicles.remove(&collider);
                    self.vehicles.remove(&victim);
                }
                self.collided.push((collider, victim));
            }
        }
    }

    fn report(&self, collider: &str, victim: &str, events: &mut StepEvents) {
        events.collisions.push(Collision {
            collider: collider.into(),
            victim: victim.into(),
            kind: "collision".into(),
            lane: "road_0".into(),
            position_m: 0.0,
        });
    }

    fn leader_of(&self, me: &Departure, lookahead_m: f64) -> Option<Leader> {
        self.vehicles
            .values()
            .filter(|other| other.id != me.id && other.lane == me.lane && other.x > me.x)
            .map(|other| (other, other.x - me.x - TYPE_LIMITS.length_m))
            .filter(|(_, gap)| *gap <= lookahead_m)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(other, gap)| Leader {
                id: other.id.clone(),
                gap_m: gap - TYPE_LIMITS.min_gap_m,
            })
    }

    fn vehicle(&self, id: &str) -> Result<&Departure, SimError> {
        self.vehicles
            .get(id)
            .ok_or_else(|| SimError::Sumo(format!("Vehicle '{id}' is not known")))
    }

    fn vehicle_mut(&mut self, id: &str) -> Result<&mut Departure, SimError> {
        self.vehicles
            .get_mut(id)
            .ok_or_else(|| SimError::Sumo(format!("Vehicle '{id}' is not known")))
    }
}

/// Every vType's limits in the script: the bundled UAV's.
pub const TYPE_LIMITS: TypeLimits = TypeLimits {
    accel: 2.5,
    decel: 4.5,
    length_m: 2.0,
    min_gap_m: 5.0,
};

impl TrafficSim for ScriptedSim {
    fn backend(&self) -> Backend {
        Backend::Libsumo
    }

    fn start(&mut self, _args: &[String]) -> Result<(), SimError> {
        self.step = 0;
        self.vehicles.clear();
        self.departed.clear();
        self.arrived.clear();
        self.collided.clear();
        self.commands.clear();
        Ok(())
    }

    fn step(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        self.step += 1;
        for vehicle in self.vehicles.values_mut() {
            vehicle.x += vehicle.speed * self.step_s;
        }
        if self.repeat_collisions {
            for (collider, victim) in &self.collided {
                self.report(collider, victim, events);
            }
        }
        let now: Vec<Event> = self
            .script
            .iter()
            .filter(|(step, _)| *step == self.step)
            .map(|(_, event)| event.clone())
            .collect();
        for event in now {
            self.happen(event, events);
        }
        Ok(())
    }

    fn refresh_vehicles(&mut self, events: &mut StepEvents) -> Result<(), SimError> {
        events.departed.append(&mut self.departed);
        events.arrived.append(&mut self.arrived);
        Ok(())
    }

    fn time(&self) -> Result<f64, SimError> {
        Ok(self.step as f64 * self.step_s)
    }

    fn track(&mut self, _id: &str, _leader_lookahead_m: f64) -> Result<(), SimError> {
        Ok(())
    }

    fn read_states(
        &mut self,
        ids: &[String],
        leader_lookahead_m: f64,
        out: &mut Vec<VehicleState>,
    ) -> Result<(), SimError> {
        out.clear();
        for id in ids {
            let Ok(me) = self.vehicle(id) else { continue };
            out.push(VehicleState {
                id: id.clone(),
                x: me.x,
                y: 0.0,
                speed: me.speed,
                angle_deg: 90.0,
                lane_index: me.lane,
                lane_id: format!("road_{}", me.lane),
                leader: self.leader_of(me, leader_lookahead_m),
            });
        }
        Ok(())
    }

    fn vehicle_type(&self, id: &str) -> Result<String, SimError> {
        Ok(self.vehicle(id)?.vtype.clone())
    }

    fn type_limits(&mut self, _type_id: &str) -> Result<TypeLimits, SimError> {
        Ok(TYPE_LIMITS)
    }

    fn speed(&self, id: &str) -> Result<f64, SimError> {
        Ok(self.vehicle(id)?.speed)
    }

    fn lane_count(&mut self, _lane_id: &str) -> Result<i32, SimError> {
        Ok(self.lanes)
    }

    fn set_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        self.vehicle_mut(id)?.speed = speed;
        self.commands.push(Command::Speed(id.into(), speed));
        Ok(())
    }

    fn set_max_speed(&mut self, id: &str, speed: f64) -> Result<(), SimError> {
        self.commands.push(Command::MaxSpeed(id.into(), speed));
        Ok(())
    }

    fn set_speed_mode(&mut self, id: &str, mode: SpeedMode) -> Result<(), SimError> {
        self.commands.push(Command::SpeedMode(id.into(), mode));
        Ok(())
    }

    fn set_lane_change_mode(&mut self, id: &str, mode: LaneChangeMode) -> Result<(), SimError> {
        self.commands.push(Command::LaneChangeMode(id.into(), mode));
        Ok(())
    }

    fn change_lane(&mut self, id: &str, lane_index: i32, _duration_s: f64) -> Result<(), SimError> {
        self.vehicle_mut(id)?.lane = lane_index;
        self.commands
            .push(Command::ChangeLane(id.into(), lane_index));
        Ok(())
    }

    fn remove(&mut self, id: &str) -> Result<(), SimError> {
        self.vehicles.remove(id);
        self.commands.push(Command::Remove(id.into()));
        Ok(())
    }

    fn version(&self) -> Result<String, SimError> {
        Ok("scripted".into())
    }

    fn net_boundary(&self) -> Result<[f64; 4], SimError> {
        Ok([0.0, -20.0, 3000.0, 20.0])
    }

    fn close(&mut self) {}
}
