//! Building a [`Vehicle`] without building it on the stack (issue 14, "static placement"):
//! [`Vehicle::empty`] is a `const fn`, so a board's `static` starts valid (in `.data`) with no
//! run-time construction, and [`Vehicle::configure`] sets it up in place, member by member, so no
//! ~13 kB aggregate passes through stack temporaries. A board that keeps the vehicle in a
//! zero-initialised `static` (`.bss`, no flash image) configures it the same way: zero bits are
//! an unconfigured [`Vehicle`] (its documentation). [`Vehicle::new`] is `empty` + `configure`
//! (one home for the start-up logic), and [`Vehicle::reboot`] is the same restart in place.
//! Figures and the board side: docs/embedded.md, "Putting the core on a board".

use super::{config, Vehicle, VehicleModel};
use crate::airframe::{Airframe, MAX_ROTORS};
use crate::allocation::{all_rotors_mask, Allocator};
use crate::commander::{Commander, FailureDetector};
use crate::control::ControlStack;
#[cfg(feature = "ekf")]
use crate::estimation::Estimation;
use crate::geofence::RallyPoints;
use crate::params::Params;
use crate::MAT3_IDENTITY;

impl VehicleModel {
    /// The model of an unconfigured vehicle: [`Airframe::UNCONFIGURED`] (no rotors), mass
    /// 1 kg, unit inertia (kg m^2, FRD). Only a placeholder until [`Vehicle::configure`].
    pub const UNCONFIGURED: Self = Self {
        airframe: Airframe::UNCONFIGURED,
        mass_kg: 1.0,
        inertia_frd_kgm2: MAT3_IDENTITY,
    };
}

impl Vehicle {
    /// An unconfigured vehicle, built at compile time: [`VehicleModel::UNCONFIGURED`], default
    /// parameters, disarmed. It has no rotors, so every step commands 0 rad/s (the allocator
    /// refuses every wrench); call [`Self::configure`] before flight. For a `static`:
    /// `static VEHICLE: Cell = Cell::new(Vehicle::empty())` (see the embedded example's
    /// `board.rs`).
    pub const fn empty() -> Self {
        Self {
            model: VehicleModel::UNCONFIGURED,
            params: Params::new(),
            commander: Commander::new(),
            #[cfg(feature = "mission")]
            mission: crate::mission::Mission::new(),
            #[cfg(feature = "geofence")]
            geofence: crate::geofence::Geofence::new(),
            rally: RallyPoints::new(),
            #[cfg(all(feature = "mission", feature = "geofence"))]
            feasibility: super::parts::FenceFeasibility::NEW,
            allocator: Allocator::UNCONFIGURED,
            control: ControlStack::UNCONFIGURED,
            last_thrust_n: 0.0,
            last_thrust_cmd_n: 0.0,
            detector: FailureDetector::new(),
            last_omega_cmd_rad_s: [0.0; MAX_ROTORS],
            last_step_s: None,
            dt_s: config::DEFAULT_DT_S,
            #[cfg(feature = "ekf")]
            estimation: Estimation::new(),
        }
    }

    /// Flight software for `model` with parameters `params`: [`Self::empty`] then
    /// [`Self::configure`]. A board that keeps the vehicle in a `static` calls `configure` on
    /// it instead (this returns ~13 kB by value).
    pub fn new(model: VehicleModel, params: Params) -> Self {
        let mut v = Self::empty();
        v.configure(&model, &params);
        v
    }

    /// Set this vehicle up, in place, for `model` with parameters `params`, as [`Self::new`]
    /// would build it: disarmed, no mission, no geofence, no rally points, every rotor healthy,
    /// the estimator OCT_EST_* asks for. Whatever the vehicle held before is dropped. Each member
    /// is written through `&mut self`, so the stack only carries the largest member being set
    /// (not the whole vehicle); `model` and `params` are copied in (by reference, so the caller
    /// needs no copy of its own either).
    pub fn configure(&mut self, model: &VehicleModel, params: &Params) {
        self.model = *model;
        self.params = *params;
        self.restart();
        self.clear_storage();
    }

    /// Power cycle: a new commander (disarmed, Hold, no flight termination, no home), every rotor
    /// healthy again, the estimator restarted from rest; parameters and the mission are kept
    /// (PX4 keeps both in storage), and so are the geofence and the rally points.
    pub fn reboot(&mut self) {
        self.restart();
    }

    /// Everything but the model, the parameters and the stored mission, geofence and rally
    /// points, as at power-on. Out of line, as are its two large parts: their temporaries (the
    /// allocator and its pseudo-inverse, the control stack) leave the stack one after the other.
    #[inline(never)]
    fn restart(&mut self) {
        self.restart_allocator();
        self.restart_control();
        self.commander = Commander::new();
        #[cfg(all(feature = "mission", feature = "geofence"))]
        {
            self.feasibility = super::parts::FenceFeasibility::NEW;
        }
        self.last_thrust_n = 0.0;
        self.last_thrust_cmd_n = 0.0;
        self.detector = FailureDetector::new();
        self.last_omega_cmd_rad_s = [0.0; MAX_ROTORS];
        self.last_step_s = None;
        self.dt_s = config::DEFAULT_DT_S;
        #[cfg(feature = "ekf")]
        {
            self.estimation = Estimation::new();
        }
    }

    /// The allocator of the model's airframe, every rotor healthy.
    #[inline(never)]
    fn restart_allocator(&mut self) {
        self.allocator = Allocator::new(&self.model.airframe);
    }

    /// The controller OCT_CTRL selects and the estimator OCT_EST_* asks for, now (a fresh stack
    /// has no compensation to ramp out).
    #[inline(never)]
    fn restart_control(&mut self) {
        self.control = ControlStack::without_estimator(
            config::controller_kind(&self.params),
            Self::controller_params(
                &self.model,
                &self.params,
                all_rotors_mask(self.model.airframe.rotor_count()),
            ),
        );
        config::sync_estimator(&mut self.control, &self.params, config::DEFAULT_DT_S);
    }

    /// No mission, no geofence, no rally points (out of line, like [`Self::restart`]).
    #[inline(never)]
    fn clear_storage(&mut self) {
        #[cfg(feature = "mission")]
        self.mission.reset();
        #[cfg(feature = "geofence")]
        {
            self.geofence = crate::geofence::Geofence::new();
        }
        self.rally = RallyPoints::new();
    }
}
