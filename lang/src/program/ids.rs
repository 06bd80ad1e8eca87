//! Typed references of the checked program: the checker resolves every name a
//! script writes (objects, fixtures, hands, fingers, joints, grasp contacts, force
//! areas) once, to an index into the program's lists, so the runtime never looks a
//! name up. A name survives only where it is shown to a user ([`Program::name_of`]).
//!
//! Ids are stable while a program grows (a session appends to the lists and never
//! reorders them). They serialise as plain numbers (`BodyRef` as `{"Object": 0}`).

use super::{Finger, ForceArea, GraspContact, Hand, Joint, Object, Program};
use serde::{Deserialize, Serialize};
use std::ops::Index;

macro_rules! id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub u32);

        impl $name {
            /// The index into the program's list.
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// The id of list entry `i`.
            pub fn of(i: usize) -> Self {
                Self(u32::try_from(i).expect("the checker bounds every list far below 2^32"))
            }
        }
    };
}

id!(
    /// An entry of [`Program::objects`].
    ObjectId
);
id!(
    /// An entry of [`Program::fixtures`].
    FixtureId
);
id!(
    /// An entry of [`Program::hands`].
    HandId
);
id!(
    /// An entry of [`Program::force_areas`].
    ForceAreaId
);
id!(
    /// An entry of [`Program::grasps`].
    GraspId
);

/// A finger of a hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FingerRef {
    /// The hand.
    pub hand: HandId,
    /// Index into the hand's `fingers`.
    pub finger: u32,
}

/// A joint of a finger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct JointRef {
    /// The finger.
    pub finger: FingerRef,
    /// Index into the finger's `joints`.
    pub joint: u32,
}

/// A contact of a grasp (named in a script by its finger or its label).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ContactRef {
    /// The grasp that was active where the name was written.
    pub grasp: GraspId,
    /// Index into the grasp's `contacts`.
    pub contact: u32,
}

/// A body a sensor or a report names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BodyRef {
    /// A movable object.
    Object(ObjectId),
    /// A fixture.
    Fixture(FixtureId),
    /// The fingertip of a grasp contact (only in `contact(finger, object)`).
    Contact(ContactRef),
}

impl Index<ObjectId> for Program {
    type Output = Object;
    fn index(&self, id: ObjectId) -> &Object {
        &self.objects[id.index()]
    }
}

impl Index<super::FixtureId> for Program {
    type Output = super::Fixture;
    fn index(&self, id: FixtureId) -> &super::Fixture {
        &self.fixtures[id.index()]
    }
}

impl Index<HandId> for Program {
    type Output = Hand;
    fn index(&self, id: HandId) -> &Hand {
        &self.hands[id.index()]
    }
}

impl Index<ForceAreaId> for Program {
    type Output = ForceArea;
    fn index(&self, id: ForceAreaId) -> &ForceArea {
        &self.force_areas[id.index()]
    }
}

impl Index<GraspId> for Program {
    type Output = super::Grasp;
    fn index(&self, id: GraspId) -> &super::Grasp {
        &self.grasps[id.index()]
    }
}

impl Index<FingerRef> for Program {
    type Output = Finger;
    fn index(&self, r: FingerRef) -> &Finger {
        &self[r.hand].fingers[r.finger as usize]
    }
}

impl Index<JointRef> for Program {
    type Output = Joint;
    fn index(&self, r: JointRef) -> &Joint {
        &self[r.finger].joints[r.joint as usize]
    }
}

impl Index<ContactRef> for Program {
    type Output = GraspContact;
    fn index(&self, r: ContactRef) -> &GraspContact {
        &self[r.grasp].contacts[r.contact as usize]
    }
}

impl Program {
    /// The name a script gave a body.
    pub fn name_of(&self, b: BodyRef) -> &str {
        match b {
            BodyRef::Object(o) => &self[o].name,
            BodyRef::Fixture(f) => &self[f].name,
            BodyRef::Contact(c) => &self[c].name,
        }
    }

    /// The joint's name as a script writes it: `f1.q2`.
    pub fn joint_name(&self, j: JointRef) -> String {
        format!("{}.{}", self[j.finger].name, self[j].name)
    }
}
