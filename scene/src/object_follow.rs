//! How an object moves with the hands that hold it, the one rule of the stack (the sim bridge
//! moves objects in its scene frames the same way): it keeps its pose relative to the palm of
//! the first hand that holds it; when that hand lets go, it passes to the next holder where
//! it is; with no holder left it stays where it is.

use robots::Pose;

/// An object's pose and the hands that hold it, first holder first.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowedObject {
    /// The object's pose (in the frame the palm poses are given in).
    pub pose: Pose,
    holders: Vec<String>,
    /// The pose in the first holder's palm frame.
    in_palm: Option<Pose>,
}

impl FollowedObject {
    /// An object at `pose` that no hand holds.
    pub fn new(pose: Pose) -> Self {
        FollowedObject {
            pose,
            holders: Vec::new(),
            in_palm: None,
        }
    }

    /// The hands that hold it, the one it follows first.
    pub fn holders(&self) -> &[String] {
        &self.holders
    }

    /// Whether any hand holds it.
    pub fn is_held(&self) -> bool {
        !self.holders.is_empty()
    }

    /// `hand`, its palm at `palm`, takes hold; false (and nothing changes) when it already
    /// holds the object.
    pub fn attach(&mut self, hand: &str, palm: &Pose) -> bool {
        if self.holders.iter().any(|h| h == hand) {
            return false;
        }
        if self.holders.is_empty() {
            self.in_palm = Some(palm.inverse() * self.pose);
        }
        self.holders.push(hand.to_string());
        true
    }

    /// `hand` lets go; if it was the one the object followed, the next holder takes over with
    /// its palm at `palm_of(next)`. False (and nothing changes) when `hand` did not hold it.
    pub fn detach<E>(
        &mut self,
        hand: &str,
        palm_of: impl Fn(&str) -> Result<Pose, E>,
    ) -> Result<bool, E> {
        let Some(i) = self.holders.iter().position(|h| h == hand) else {
            return Ok(false);
        };
        self.holders.remove(i);
        if i == 0 {
            self.in_palm = match self.holders.first() {
                Some(next) => Some(palm_of(next)?.inverse() * self.pose),
                None => None,
            };
        }
        Ok(true)
    }

    /// The robot moved: the object follows its first holder, whose palm is at `palm_of(hand)`.
    pub fn follow<E>(&mut self, palm_of: impl Fn(&str) -> Result<Pose, E>) -> Result<(), E> {
        if let (Some(hand), Some(in_palm)) = (self.holders.first(), self.in_palm) {
            self.pose = palm_of(hand)? * in_palm;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Pose, b: &Pose) -> bool {
        (a.translation.vector - b.translation.vector).norm() < 1e-12
            && a.rotation.angle_to(&b.rotation) < 1e-12
    }

    #[test]
    fn follows_the_first_holder_passes_on_and_stays_when_let_go() {
        let mut o = FollowedObject::new(Pose::translation(0.4, 0.0, 0.7));
        let right = Pose::translation(0.4, 0.0, 0.8);
        assert!(o.attach("right", &right));
        assert!(
            !o.attach("right", &right),
            "a second attach changes nothing"
        );
        // The right palm moves up 10 cm: the object with it.
        let up = |h: &str| -> Result<Pose, String> {
            Ok(match h {
                "right" => Pose::translation(0.4, 0.0, 0.9),
                _ => Pose::translation(0.4, 0.05, 0.8),
            })
        };
        o.follow(up).unwrap();
        assert!(close(&o.pose, &Pose::translation(0.4, 0.0, 0.8)));
        // The left hand takes hold too; the object still follows the right one.
        assert!(o.attach("left", &up("left").unwrap()));
        assert_eq!(o.holders(), ["right", "left"]);
        // The right lets go: the left carries it from where it is.
        assert!(o.detach("right", up).unwrap());
        let away = |_: &str| -> Result<Pose, String> { Ok(Pose::translation(0.4, 0.15, 0.8)) };
        o.follow(away).unwrap();
        assert!(close(&o.pose, &Pose::translation(0.4, 0.10, 0.8)));
        // The left lets go: it stays; a hand that does not hold it cannot let go.
        assert!(o.detach("left", away).unwrap());
        assert!(!o.is_held());
        assert!(!o.detach("left", away).unwrap());
        o.follow(up).unwrap();
        assert!(close(&o.pose, &Pose::translation(0.4, 0.10, 0.8)));
    }
}
