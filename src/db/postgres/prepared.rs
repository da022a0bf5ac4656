//! A connection that prepares each statement once: a statement sent as text is parsed and planned
//! anew on every call, in a round trip of its own before the one that runs it, and on a server a
//! round trip is most of what a small read costs. Named prepared statements live as long as the
//! connection, whatever becomes of the transaction they were prepared in.

use std::collections::HashMap;

use ::postgres::types::ToSql;
use ::postgres::{Client, Error, Row, Statement, Transaction};

type Params<'p> = &'p [&'p (dyn ToSql + Sync)];

pub struct Prepared {
    client: Client,
    statements: HashMap<String, Statement>,
}

/// A transaction on a [`Prepared`] connection, preparing through the same cache.
pub struct PreparedTx<'a> {
    tx: Transaction<'a>,
    statements: &'a mut HashMap<String, Statement>,
}

fn statement(
    statements: &mut HashMap<String, Statement>,
    prepare: impl FnOnce(&str) -> Result<Statement, Error>,
    sql: &str,
) -> Result<Statement, Error> {
    if let Some(s) = statements.get(sql) {
        return Ok(s.clone());
    }
    let s = prepare(sql)?;
    statements.insert(sql.to_string(), s.clone());
    Ok(s)
}

/// The reads both give, each on a statement prepared once.
macro_rules! prepared_calls {
    ($client:ident) => {
        pub fn query(&mut self, sql: &str, params: Params) -> Result<Vec<Row>, Error> {
            let s = statement(&mut self.statements, |q| self.$client.prepare(q), sql)?;
            self.$client.query(&s, params)
        }

        pub fn query_one(&mut self, sql: &str, params: Params) -> Result<Row, Error> {
            let s = statement(&mut self.statements, |q| self.$client.prepare(q), sql)?;
            self.$client.query_one(&s, params)
        }

        pub fn query_opt(&mut self, sql: &str, params: Params) -> Result<Option<Row>, Error> {
            let s = statement(&mut self.statements, |q| self.$client.prepare(q), sql)?;
            self.$client.query_opt(&s, params)
        }
    };
}

impl<'a> PreparedTx<'a> {
    prepared_calls!(tx);

    pub fn execute(&mut self, sql: &str, params: Params) -> Result<u64, Error> {
        let s = statement(self.statements, |q| self.tx.prepare(q), sql)?;
        self.tx.execute(&s, params)
    }

    pub fn commit(self) -> Result<(), Error> {
        self.tx.commit()
    }

    /// The transaction itself, for what prepares nothing (a copy's bulk statements).
    pub fn into_inner(self) -> Transaction<'a> {
        self.tx
    }
}

impl Prepared {
    pub fn new(client: Client) -> Prepared {
        Prepared { client, statements: HashMap::new() }
    }

    prepared_calls!(client);

    pub fn transaction(&mut self) -> Result<PreparedTx<'_>, Error> {
        Ok(PreparedTx { tx: self.client.transaction()?, statements: &mut self.statements })
    }

    /// The connection as the `postgres` crate gives it (a transaction of a chosen isolation).
    pub fn client(&mut self) -> &mut Client {
        &mut self.client
    }
}
